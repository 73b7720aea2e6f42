//! `surge study trip`: the emergency-shutdown study of a scenario.

use crate::cli::TripArgs;
use crate::output::{num, print, print_json};
use crate::plot::{BLUE, GREEN, ORANGE};
use crate::scenario::Scenario;
use anyhow::{Context, Result, anyhow};
use serde_json::json;
use std::fmt::Write;
use surge::sim::{TripBracket, TripStudyOptions, trip_study};

/// A bracket's ends in physical units, where the scenario has a machine: the stroke in seconds,
/// the inertia in kg m² (with `shaft.tip_radius`).
type Physical<'a> = &'a dyn Fn(&str, f64) -> Option<(f64, &'static str)>;

fn bracket_text(what: &str, b: &TripBracket, phys: Physical<'_>) -> String {
    match (b.bracket, &b.note) {
        (Some((safe, surges)), _) => format!(
            "{what} ({}): between {} (safe) and {} (unsafe){}, searched {}..{} in {} runs",
            b.parameter,
            num(safe),
            num(surges),
            match (phys(b.parameter, safe), phys(b.parameter, surges)) {
                (Some((a, unit)), Some((c, _))) => format!(" = {} and {} {unit}", num(a), num(c)),
                _ => String::new(),
            },
            num(b.range.0),
            num(b.range.1),
            b.runs
        ),
        (None, Some(note)) => format!(
            "{what} ({}): none in {}..{}: {note}",
            b.parameter,
            num(b.range.0),
            num(b.range.1)
        ),
        (None, None) => format!("{what} ({}): no result", b.parameter),
    }
}

/// The margin convention in words.
pub fn convention_name(c: surge::control::MarginConvention) -> &'static str {
    match c {
        surge::control::MarginConvention::OfSurgeFlow => "(Q − Q_s)/Q_s",
        surge::control::MarginConvention::OfOperatingFlow => "(Q − Q_s)/Q",
    }
}

/// A bracket's ends in physical units, where the scenario has a machine: the stroke in seconds,
/// the inertia in kg m² (with the shaft's tip radius).
fn physical(
    machine: Option<&surge::machine::Machine>,
    tip_radius: Option<f64>,
) -> impl Fn(&str, f64) -> Option<(f64, &'static str)> + '_ {
    move |parameter, v| {
        let m = machine?;
        match parameter {
            "valve.open_time" => Some((m.model_time_to_seconds(v), "s")),
            "shaft.inertia" => Some((m.inertia_kg_m2(v, tip_radius?), "kg m²")),
            _ => None,
        }
    }
}

/// Run the trip study of a scenario and return its JSON (for the Python package).
pub fn trip_study_json(
    scenario: &Scenario,
    src: &str,
    dir: &std::path::Path,
    opts: &TripStudyOptions,
) -> Result<serde_json::Value> {
    let case = scenario.to_case_in(src, dir)?;
    let lines = case
        .lines
        .clone()
        .ok_or_else(|| anyhow!("a trip study needs [shaft] on the coupled plant"))?;
    let phys = physical(
        case.machine.as_ref(),
        scenario.shaft.as_ref().and_then(|s| s.tip_radius),
    );
    let study = trip_study(&case.config, &case.controller, &lines, opts)
        .map_err(|e| crate::scenario::locate_error(src, e))?;
    Ok(trip_json(
        &study,
        &lines,
        "scenario",
        scenario.name.as_deref(),
        &phys,
    ))
}

/// `surge study trip FILE`.
pub fn trip(a: TripArgs) -> Result<()> {
    let (scenario, src) = Scenario::read(&a.file)?;
    let label = a.file.display().to_string();
    let dir = a.file.parent().unwrap_or(std::path::Path::new("."));
    let case = scenario
        .to_case_in(&src, dir)
        .with_context(|| format!("scenario {label}"))?;
    let lines = case.lines.clone().ok_or_else(|| {
        anyhow!("scenario {label}: a trip study needs [shaft] on the coupled plant")
    })?;
    let pair = |r: Option<crate::cli::SearchRange>| r.map(|r| (r.0, r.1));
    let opts = TripStudyOptions {
        open_time: pair(a.open_time),
        capacity: pair(a.capacity),
        inertia: pair(a.inertia),
        iterations: a.iterations as usize,
        criterion: match a.criterion {
            crate::cli::TripCriterionArg::SurgeOrExcursion => {
                surge::sim::TripCriterion::SurgeOrExcursion
            }
            crate::cli::TripCriterionArg::SurgeOnly => surge::sim::TripCriterion::SurgeOnly,
        },
    };
    let phys = physical(
        case.machine.as_ref(),
        scenario.shaft.as_ref().and_then(|s| s.tip_radius),
    );
    let study = trip_study(&case.config, &case.controller, &lines, &opts)
        .map_err(|e| crate::scenario::locate_error(&src, e))
        .with_context(|| format!("trip study of {label}"))?;
    if let Some(p) = &a.plot {
        let mut paths = vec![("the case as given", &study.baseline.path[..], BLUE)];
        let ends;
        if let Some((safe, surges)) = &study.open_time.ends {
            let u = crate::units::Shown::of(&case);
            ends = (
                format!("opening stroke {} (safe)", u.time(safe.value)),
                format!("opening stroke {} (unsafe)", u.time(surges.value)),
            );
            paths.push((&ends.0, &safe.path[..], GREEN));
            paths.push((&ends.1, &surges.path[..], ORANGE));
        }
        let fig = crate::plot::map_paths_figure(
            "trip",
            &format!(
                "Trip study: {}",
                scenario.name.clone().unwrap_or_else(|| label.clone())
            ),
            &lines,
            &paths,
        );
        crate::plot::write_figure(&fig, p)?;
        eprintln!("wrote {}", p.display());
    }
    if a.json {
        return print_json(&trip_json(
            &study,
            &lines,
            &label,
            scenario.name.as_deref(),
            &phys,
        ));
    }
    let b = &study.baseline;
    let u = crate::units::Shown::of(&case);
    let mut out = String::new();
    writeln!(out, "trip study of {label} ({} runs)", study.runs)?;
    writeln!(
        out,
        "the case as given: {}{}; {} detected surge(s){}; smallest margin from the SLL {} ({}) at t = {}; smallest speed {}",
        match (&b.failed, b.surged, b.sll_excursion) {
            (Some(_), _, _) => "FAILED numerically",
            (None, true, _) => "SURGES",
            (None, false, true) => "no surge, but an SLL EXCURSION",
            (None, false, false) => "stays out of surge, no SLL excursion",
        },
        b.failed
            .as_ref()
            .map(|w| format!(" ({w})"))
            .unwrap_or_default(),
        b.detected_surges,
        b.first_detection_time
            .map(|t| format!(", the first at t = {}", u.time(t)))
            .unwrap_or_default(),
        num(b.min_sll_margin),
        convention_name(lines.convention),
        u.time(b.min_sll_margin_time),
        u.speed(b.min_speed)
    )?;
    for (what, b) in [
        ("slowest opening stroke that keeps it out", &study.open_time),
        ("smallest valve capacity", &study.capacity),
        ("smallest rotor inertia", &study.inertia),
    ] {
        writeln!(out, "{}", bracket_text(what, b, &phys))?;
    }
    print(&out)
}

/// The JSON of a trip study (what `surge study trip --json` prints and the Python package
/// returns).
pub fn trip_json(
    study: &surge::sim::TripStudy,
    lines: &surge::control::SurgeLines,
    label: &str,
    name: Option<&str>,
    phys: Physical<'_>,
) -> serde_json::Value {
    let strip = |b: &TripBracket| {
        let physical = b.bracket.and_then(|(safe, surges)| {
            let (a, unit) = phys(b.parameter, safe)?;
            Some(json!({"bracket": [a, phys(b.parameter, surges)?.0], "unit": unit}))
        });
        json!({
            "parameter": b.parameter, "range": b.range, "bracket": b.bracket,
            "physical": physical,
            "note": b.note, "runs": b.runs,
            "failed_runs": b.failed_runs.iter().map(|(v, why)| json!({"value": v, "reason": why})).collect::<Vec<_>>(),
            "ends": b.ends.as_ref().map(|(s, u)| json!({
                "safe": {"value": s.value, "surge": s.surged, "surged": s.surged, "sll_excursion": s.sll_excursion, "min_sll_margin": s.min_sll_margin},
                "surges": {"value": u.value, "surge": u.surged, "surged": u.surged, "sll_excursion": u.sll_excursion, "detected_surges": u.detected_surges, "first_detection_time": u.first_detection_time, "min_sll_margin": u.min_sll_margin},
            })),
        })
    };
    let b = &study.baseline;
    json!({
        "scenario": label, "name": name, "runs": study.runs,
        "baseline": {
            "surge": b.surged, "surged": b.surged, "sll_excursion": b.sll_excursion,
            "unsafe": b.unsafe_run, "failed": b.failed, "detected_surges": b.detected_surges,
            "first_detection_time": b.first_detection_time,
            "min_sll_margin": b.min_sll_margin, "min_sll_margin_time": b.min_sll_margin_time,
            "min_speed": b.min_speed, "margin_convention": lines.convention,
        },
        "open_time": strip(&study.open_time),
        "capacity": strip(&study.capacity),
        "inertia": strip(&study.inertia),
    })
}

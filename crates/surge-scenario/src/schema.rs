//! The JSON Schema of scenario and sweep files, and the key reference generated
//! from it (`docs/scenarios.md` is this command's `--markdown` output, checked by a test).

use anyhow::Result;
use serde_json::Value;
use std::fmt::Write;

/// The JSON Schema of a scenario file: the keys that take SI (`"1.8 s"`) also take a string.
pub fn scenario_schema() -> Value {
    let mut root =
        serde_json::to_value(schemars::schema_for!(crate::Scenario)).unwrap_or(Value::Null);
    for key in si_keys() {
        let (section, field) = key.split_once('.').unwrap_or(("", key));
        let Some(def) = section_def(&root, section) else {
            continue;
        };
        if let Some(v) = root
            .pointer_mut(&format!("/$defs/{def}/properties/{field}"))
            .filter(|v| v.get("x-si").is_none())
        {
            allow_unit_strings(v);
            v["x-si"] = Value::Bool(true);
        }
    }
    // The network's entries: their SI keys by name.
    for (table, field, _) in crate::quantities::NETWORK_SI_KEYS {
        let def = if *table == "volumes" {
            "VolumeSection"
        } else {
            "LinkSection"
        };
        if let Some(v) = root
            .pointer_mut(&format!("/$defs/{def}/properties/{field}"))
            .filter(|v| v.get("x-si").is_none())
        {
            allow_unit_strings(v);
            v["x-si"] = Value::Bool(true);
        }
    }
    root
}

/// Every key that takes a value with its unit (the `[[t, value]]` tables included).
fn si_keys() -> Vec<&'static str> {
    use crate::quantities::{POINT_KEYS, SI_KEYS};
    SI_KEYS.iter().chain(POINT_KEYS).map(|(k, _)| *k).collect()
}

/// The `$defs` name of a top-level section (`valve` → `ValveSection`).
fn section_def(root: &Value, section: &str) -> Option<String> {
    let mut v = root.get("properties")?.get(section)?;
    for _ in 0..3 {
        if let Some(r) = v.get("$ref").and_then(Value::as_str) {
            return Some(r.trim_start_matches("#/$defs/").to_string());
        }
        v = v
            .get("anyOf")?
            .as_array()?
            .iter()
            .find(|a| a.get("type") != Some(&Value::String("null".into())))?;
    }
    None
}

/// Wherever `v` takes a number, it also takes a string with a unit.
fn allow_unit_strings(v: &mut Value) {
    let is_number = |t: &Value| match t {
        Value::String(s) => s == "number",
        Value::Array(a) => a.iter().any(|x| x == "number"),
        _ => false,
    };
    if v.get("type").is_some_and(is_number) {
        let mut number = v.clone();
        let obj = number.as_object_mut().expect("a schema object");
        let keep: Vec<(String, Value)> = ["description", "default"]
            .iter()
            .filter_map(|k| obj.remove(*k).map(|x| (k.to_string(), x)))
            .collect();
        let mut out = serde_json::json!({"anyOf": [number, {
            "type": "string",
            "pattern": "^\\s*[-+]?[0-9.]+([eE][-+]?[0-9]+)?\\s*\\S+",
            "description": "a value with its unit (needs [machine])"
        }]});
        for (k, x) in keep {
            out[k] = x;
        }
        *v = out;
        return;
    }
    match v {
        Value::Object(o) => o.values_mut().for_each(allow_unit_strings),
        Value::Array(a) => a.iter_mut().for_each(allow_unit_strings),
        _ => {}
    }
}

/// The JSON Schema of a sweep file.
pub fn sweep_schema() -> Value {
    serde_json::to_value(schemars::schema_for!(crate::sweep::SweepFile)).unwrap_or(Value::Null)
}

fn resolve<'a>(root: &'a Value, v: &'a Value) -> &'a Value {
    if let Some(r) = v.get("$ref").and_then(Value::as_str) {
        let name = r.trim_start_matches("#/$defs/");
        return root["$defs"]
            .get(name)
            .map(|d| resolve(root, d))
            .unwrap_or(v);
    }
    for key in ["anyOf", "oneOf"] {
        if let Some(alts) = v.get(key).and_then(Value::as_array) {
            let non_null: Vec<&Value> = alts
                .iter()
                .filter(|a| a.get("type") != Some(&Value::String("null".into())))
                .collect();
            if non_null.len() == 1 {
                return resolve(root, non_null[0]);
            }
        }
    }
    v
}

fn type_name(root: &Value, v: &Value) -> String {
    let r = resolve(root, v);
    if let Some(e) = r.get("enum").and_then(Value::as_array) {
        return e
            .iter()
            .map(|x| format!("`{}`", x.as_str().unwrap_or(&x.to_string())))
            .collect::<Vec<_>>()
            .join(" \\| ");
    }
    if let Some(alts) = r
        .get("oneOf")
        .or_else(|| r.get("anyOf"))
        .and_then(Value::as_array)
    {
        let names: Vec<String> = alts
            .iter()
            .filter_map(|a| {
                a.get("const")
                    .or_else(|| a.get("enum").and_then(|e| e.get(0)))
                    .and_then(Value::as_str)
                    .map(|c| format!("`{c}`"))
            })
            .collect();
        if !names.is_empty() {
            return names.join(" \\| ");
        }
        return alts
            .iter()
            .map(|a| type_name(root, a))
            .filter(|t| t != "null")
            .collect::<Vec<_>>()
            .join(" or ");
    }
    match r.get("type") {
        Some(Value::String(t)) if t == "array" => match r.get("items") {
            Some(i) => format!("array of {}", type_name(root, i)),
            None => "array".into(),
        },
        Some(Value::String(t)) => t.clone(),
        Some(Value::Array(ts)) => ts
            .iter()
            .filter_map(Value::as_str)
            .filter(|t| *t != "null")
            .collect::<Vec<_>>()
            .join(" or "),
        _ => "table".into(),
    }
}

/// The SI units a key takes, for the reference.
fn si_units_of(key: &str) -> Option<String> {
    use crate::quantities::{POINT_KEYS, Quantity, SI_KEYS, quantity_of};
    if let Some((_, q)) = SI_KEYS.iter().find(|(k, _)| *k == key) {
        return Some(format!("`\"… unit\"` in {}", q.units()));
    }
    if key.starts_with("network.")
        && let Some(q) = quantity_of(key)
    {
        return Some(format!("`\"… unit\"` in {}", q.units()));
    }
    let (_, q) = POINT_KEYS.iter().find(|(k, _)| *k == key)?;
    Some(format!(
        "each row's time in {} and its value in {}",
        Quantity::Time.units(),
        q.units()
    ))
}

fn one_line(s: &str) -> String {
    s.split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .replace('|', "\\|")
}

fn table(out: &mut String, root: &Value, section: &str, obj: &Value) -> Result<()> {
    let Some(props) = obj.get("properties").and_then(Value::as_object) else {
        return Ok(());
    };
    let required: Vec<&str> = obj
        .get("required")
        .and_then(Value::as_array)
        .map(|r| r.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    writeln!(out, "| key | type | default | meaning |")?;
    writeln!(out, "|---|---|---|---|")?;
    for (k, v) in props {
        let default = match v.get("default") {
            Some(Value::Null) | None if required.contains(&k.as_str()) => "required".to_string(),
            Some(Value::Null) | None => "—".to_string(),
            Some(d) => format!("`{d}`"),
        };
        let desc = v
            .get("description")
            .or_else(|| resolve(root, v).get("description"))
            .and_then(Value::as_str)
            .unwrap_or("");
        let key = if section.is_empty() {
            k.clone()
        } else {
            format!("{section}.{k}")
        };
        let (ty, si) = match si_units_of(&key) {
            Some(u) => (
                if type_name(root, v).starts_with("array") {
                    "array of `[t, value]`, numbers or strings with a unit".to_string()
                } else {
                    "number, or string with a unit".to_string()
                },
                format!(" In SI with `[machine]`: {u}."),
            ),
            None => (type_name(root, v), String::new()),
        };
        writeln!(
            out,
            "| `{key}` | {ty} | {default} | {}{si} |",
            one_line(desc)
        )?;
    }
    Ok(())
}

/// The key reference as Markdown, generated from the two schemas.
pub fn markdown() -> Result<String> {
    let mut out = String::new();
    writeln!(out, "# Scenario and sweep files\n")?;
    writeln!(
        out,
        "Generated by `surge schema --markdown` from the JSON Schema that `surge schema` prints (a test keeps this file in step with it). Point your editor's TOML support (Taplo / Even Better TOML) at that schema for completion and checking. Every key given takes effect or is an error naming it and its line; a command-line flag is the key's path (`--valve-tau` sets `valve.tau`). A bare number is in model units: times are the model's time (with `[machine]`, `1/omega_H` seconds each), flows and pressures non-dimensional unless a key says otherwise. With `[machine]`, every time, flow, pressure, speed, torque and inertia key also takes its value in SI as a string with the unit, `t_end = \"13.5 s\"`, `start = \"10.7 kg/s\"`, `back_pressure = \"1.689 bar\"` (absolute), `speed.target = \"9000 rpm\"` (needs `machine.rpm`), `drive_torque = \"120 N m\"`, `inertia = \"8 kg m2\"` (need the tip radius); the table below names the units each key takes. Sweep values are in model units.\n"
    )?;
    let root = scenario_schema();
    writeln!(out, "## Scenario files\n")?;
    if let Some(d) = root.get("description").and_then(Value::as_str) {
        writeln!(out, "{}\n", one_line(d))?;
    }
    let props = root
        .get("properties")
        .and_then(Value::as_object)
        .cloned()
        .unwrap_or_default();
    let mut top = serde_json::Map::new();
    for (k, v) in &props {
        let r = resolve(&root, v);
        let tables = r
            .get("items")
            .is_some_and(|i| resolve(&root, i).get("properties").is_some());
        if r.get("properties").is_none() && !tables {
            top.insert(k.clone(), v.clone());
        }
    }
    writeln!(out, "### Top level\n")?;
    table(
        &mut out,
        &root,
        "",
        &serde_json::json!({"properties": top, "required": root.get("required").cloned().unwrap_or(Value::Null)}),
    )?;
    for (k, v) in &props {
        let r = resolve(&root, v);
        // A top-level array of tables (`[[monitor]]`): its entries' keys.
        if let Some(entry) = r
            .get("items")
            .map(|i| resolve(&root, i))
            .filter(|i| i.get("properties").is_some())
        {
            writeln!(out, "\n### `[[{k}]]`\n")?;
            if let Some(d) = v.get("description").and_then(Value::as_str) {
                writeln!(out, "{}\n", one_line(d))?;
            }
            table(&mut out, &root, k, entry)?;
            continue;
        }
        if r.get("properties").is_none() {
            continue;
        }
        writeln!(out, "\n### `[{k}]`\n")?;
        if let Some(d) = v.get("description").and_then(Value::as_str) {
            writeln!(out, "{}\n", one_line(d))?;
        }
        table(&mut out, &root, k, r)?;
        // Nested tables (e.g. [[map.line]]), and tables of named entries ([network.volumes.NAME]).
        if let Some(p) = r.get("properties").and_then(Value::as_object) {
            for (nk, nv) in p {
                let nr = resolve(&root, nv);
                if let Some(entry) = nr
                    .get("additionalProperties")
                    .map(|i| resolve(&root, i))
                    .filter(|i| i.get("properties").is_some())
                {
                    writeln!(out, "\n#### `[{k}.{nk}.NAME]`\n")?;
                    if let Some(d) = entry.get("description").and_then(Value::as_str) {
                        writeln!(out, "{}\n", one_line(d))?;
                    }
                    table(&mut out, &root, &format!("{k}.{nk}.NAME"), entry)?;
                    continue;
                }
                let item = nr.get("items").map(|i| resolve(&root, i));
                if let Some(obj) = item.filter(|i| i.get("properties").is_some()) {
                    writeln!(out, "\n#### `[[{k}.{nk}]]`\n")?;
                    table(&mut out, &root, &format!("{k}.{nk}"), obj)?;
                }
            }
        }
    }
    let sroot = sweep_schema();
    writeln!(out, "\n## Sweep files\n")?;
    if let Some(d) = sroot.get("description").and_then(Value::as_str) {
        writeln!(out, "{}\n", one_line(d))?;
    }
    table(&mut out, &sroot, "", &sroot)?;
    for name in ["RangeSpec", "RandomSpec", "Dist", "SweepOutput"] {
        if let Some(d) = sroot["$defs"].get(name) {
            writeln!(
                out,
                "\n### {}\n",
                one_line(d.get("description").and_then(Value::as_str).unwrap_or(name))
            )?;
            table(&mut out, &sroot, "", d)?;
        }
    }
    Ok(out)
}

//! Numbers that must not change: every claim of `surge reproduce` (its text and verdict), every
//! number in each example scenario's run summary, and the bench workloads' final states, against
//! `tests/golden/numbers.json` (recorded from the release before the loop was opened to users'
//! parts; `SURGE_BLESS=1` rewrites it). Numbers agree to 1e-12 relative: the step sequences are
//! the same, so in practice they agree bit for bit.

use serde_json::{Map, Value, json};
use std::path::PathBuf;

fn golden_path() -> PathBuf {
    super::common::root().join("crates/surge-cli/tests/golden/numbers.json")
}

fn current() -> Value {
    let dir = super::common::tmp("golden", "report");
    let (code, _, err) = super::common::surge(&["reproduce", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let claims: Vec<Value> =
        serde_json::from_str(&std::fs::read_to_string(dir.join("claims.json")).unwrap()).unwrap();
    let claims: Map<String, Value> = claims
        .iter()
        .map(|c| {
            (
                c["id"].as_str().unwrap().to_string(),
                json!({"ours": c["ours"], "verdict": c["verdict"]}),
            )
        })
        .collect();
    let mut scenarios = Map::new();
    let ex = super::common::root().join("examples/scenarios");
    let mut files: Vec<_> = std::fs::read_dir(&ex)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.extension().is_some_and(|e| e == "toml")
                && !p
                    .file_name()
                    .unwrap()
                    .to_str()
                    .unwrap()
                    .starts_with("sweep_")
        })
        .collect();
    files.sort();
    for f in files {
        let (_, out, _) = super::common::surge(&["run", f.to_str().unwrap(), "--json"]);
        let v: Value = serde_json::from_str(&out).unwrap_or(Value::Null);
        scenarios.insert(
            f.file_name().unwrap().to_str().unwrap().to_string(),
            v["metrics"].clone(),
        );
    }
    let (code, out, err) =
        super::common::surge(&["bench", "--json", "--only", "W1,W2,W2b,W6", "--repeat", "1"]);
    assert_eq!(code, 0, "{err}");
    let b: Value = serde_json::from_str(&out).unwrap();
    let mut bench = Map::new();
    for (w, keys) in [
        ("W1", &["final", "rhs_evals"][..]),
        ("W2", &["final_y", "rhs_evals", "switches"][..]),
        ("W2b", &["final_state", "final_y", "rhs_evals"][..]),
        ("W6", &["final", "rhs_evals"][..]),
    ] {
        let mut m = Map::new();
        for k in keys {
            m.insert(k.to_string(), b[w][k].clone());
        }
        bench.insert(w.into(), Value::Object(m));
    }
    json!({"claims": claims, "scenarios": scenarios, "bench": bench})
}

/// Compare `want` (golden) with `got`; numbers to 1e-12 relative, everything else exactly.
fn compare(path: &str, want: &Value, got: &Value, out: &mut Vec<String>) {
    match (want, got) {
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            if (a - b).abs() > 1e-12 * a.abs().max(b.abs()).max(1e-300) {
                out.push(format!("{path}: {a} became {b}"));
            }
        }
        (Value::Object(a), Value::Object(b)) => {
            for (k, v) in a {
                match b.get(k) {
                    Some(w) => compare(&format!("{path}.{k}"), v, w, out),
                    None => out.push(format!("{path}.{k}: missing")),
                }
            }
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => {
            for (i, (v, w)) in a.iter().zip(b).enumerate() {
                compare(&format!("{path}[{i}]"), v, w, out);
            }
        }
        _ if want == got => {}
        _ => out.push(format!("{path}: {want} became {got}")),
    }
}

#[test]
fn every_number_the_tool_printed_before_is_unchanged() {
    let got = current();
    if std::env::var_os("SURGE_BLESS").is_some() {
        std::fs::create_dir_all(golden_path().parent().unwrap()).unwrap();
        std::fs::write(
            golden_path(),
            serde_json::to_string_pretty(&got).unwrap() + "\n",
        )
        .unwrap();
        return;
    }
    let want: Value =
        serde_json::from_str(&std::fs::read_to_string(golden_path()).unwrap()).unwrap();
    assert_eq!(want["claims"].as_object().unwrap().len(), 18);
    assert!(want["scenarios"].as_object().unwrap().len() >= 20);
    let mut diffs = Vec::new();
    compare("", &want, &got, &mut diffs);
    assert!(
        diffs.is_empty(),
        "{} numbers changed:\n{}",
        diffs.len(),
        diffs.join("\n")
    );
}

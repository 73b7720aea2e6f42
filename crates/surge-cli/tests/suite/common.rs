//! Helpers the test modules share: run the built binary, parse its JSON, make a scratch folder.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

/// The repository root.
pub fn root() -> PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Run `surge ARGS` with `stdin` (or none): `(exit code, stdout, stderr)`.
pub fn surge_in(args: &[&str], stdin: Option<&str>) -> (i32, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_surge"))
        .args(args)
        .stdin(if stdin.is_some() {
            Stdio::piped()
        } else {
            Stdio::null()
        })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    if let Some(text) = stdin {
        child
            .stdin
            .take()
            .unwrap()
            .write_all(text.as_bytes())
            .unwrap();
    }
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Run `surge ARGS`: `(exit code, stdout, stderr)`.
pub fn surge(args: &[&str]) -> (i32, String, String) {
    surge_in(args, None)
}

/// Run `surge ARGS`, which must succeed, and parse its stdout as JSON.
pub fn json(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = surge(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap()
}

/// A fresh scratch folder, unique per test module (`module`), test (`name`) and process.
pub fn tmp(module: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("surge-{module}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run `surge sweep SWEEP ARGS --csv OUT`, which must succeed, and return the CSV.
pub fn sweep_csv(sweep: &std::path::Path, args: &[&str], out: &std::path::Path) -> String {
    let mut a = vec!["sweep", sweep.to_str().unwrap()];
    a.extend_from_slice(args);
    a.extend_from_slice(&["--csv", out.to_str().unwrap()]);
    let (code, _, err) = surge(&a);
    assert_eq!(code, 0, "{a:?}: {err}");
    std::fs::read_to_string(out).unwrap()
}

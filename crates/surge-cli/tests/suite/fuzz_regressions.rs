//! The fuzz targets' regression corpus (`fuzz/regressions/<target>/*`), replayed as ordinary tests.

use std::path::Path;

fn replay(target: &str, f: fn(&[u8])) -> usize {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/regressions")
        .join(target);
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_file() {
            let data = std::fs::read(&path).unwrap();
            f(&data);
            n += 1;
        }
    }
    n
}

#[test]
fn scenario_parser_regressions() {
    assert!(replay("scenario_parser", surge_cli::fuzzing::scenario) > 0);
}

#[test]
fn step_csv_regressions() {
    assert!(replay("step_csv", surge_cli::fuzzing::step_csv) > 0);
}

#[test]
fn cli_numbers_regressions() {
    assert!(replay("cli_numbers", surge_cli::fuzzing::numbers) > 0);
}

#[test]
fn map_files_regressions() {
    assert!(replay("map_files", surge_cli::fuzzing::map_files) > 0);
    // and the maps with the traits of real ones (the public fan map among them)
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("../surge/tests/fixtures/maps");
    let mut n = 0;
    for entry in std::fs::read_dir(&fixtures).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "map") {
            surge_cli::fuzzing::map_files(&std::fs::read(&path).unwrap());
            n += 1;
        }
    }
    assert!(n >= 2, "{n} fixture maps");
}

#[test]
fn example_scenarios_pass_the_fuzz_body() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenarios");
    for entry in std::fs::read_dir(dir).unwrap() {
        surge_cli::fuzzing::scenario(&std::fs::read(entry.unwrap().path()).unwrap());
    }
}

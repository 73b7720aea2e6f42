#!/usr/bin/env bash
# Run every fuzz target for SECONDS each (default 60), one after another, with a seed corpus
# from the example scenarios. Needs the nightly toolchain and `cargo install cargo-fuzz`.
# Crashes land in fuzz/artifacts/<target>/; copy each into fuzz/regressions/<target>/ once
# fixed, so that `cargo test` replays it (crates/surge-cli/tests/suite/fuzz_regressions.rs).
set -euo pipefail
cd "$(dirname "$0")"
secs=${1:-60}
mkdir -p corpus/scenario_parser corpus/step_csv corpus/cli_numbers corpus/map_files
cp ../examples/maps/*.csv ../examples/maps/*.map corpus/map_files/ 2>/dev/null || true
# maps with the traits of real ones: vertical choke, PR < 1, single-precision speeds, a BOM,
# surge lines crossing at interior beta (bigfanc.map: GSPy, Apache-2.0, see its NOTICE.md)
cp ../crates/surge/tests/fixtures/maps/*.map corpus/map_files/ 2>/dev/null || true
cp regressions/map_files/* corpus/map_files/ 2>/dev/null || true
cp ../examples/scenarios/*.toml corpus/scenario_parser/ 2>/dev/null || true
cp regressions/scenario_parser/* corpus/scenario_parser/ 2>/dev/null || true
printf 't,y\n0,0\n0.5,0.2\n1,0.6\n2,0.9\n4,1\n' > corpus/step_csv/seed.csv
cp regressions/step_csv/* corpus/step_csv/ 2>/dev/null || true
for s in 0.55 1e-3 -2 nan 1,2,3 "1/2,1" "1/1 2 1"; do printf '%s' "$s" > "corpus/cli_numbers/$(echo "$s" | md5sum | cut -c1-8)"; done
cp regressions/cli_numbers/* corpus/cli_numbers/ 2>/dev/null || true
for t in scenario_parser step_csv cli_numbers map_files; do
  echo "== $t for ${secs}s"
  cargo +nightly fuzz run "$t" "corpus/$t" -- -max_total_time="$secs" -rss_limit_mb=2048 2>&1 | tail -n 3
done

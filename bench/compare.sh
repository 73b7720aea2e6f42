#!/usr/bin/env bash
# Run our workloads and the peers' alternately, in one run, and rewrite BENCHMARKS.md.
#   bench/compare.sh [REPEAT]        (after `cargo build --release`; not part of CI)
# Sets up bench/.venv with numpy, scipy, control and numba on first use.
set -euo pipefail
cd "$(dirname "$0")/.."
repeat=${1:-20}
venv=bench/.venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q numpy scipy control numba
fi
py="$PWD/$venv/bin/python"
# The Python package, for the from-Python rows (rebuilt each run: it must be this checkout's).
"$venv/bin/pip" install -q ./python
bin=target/release/surge
[ -x "$bin" ] || cargo build --release -p surge-cli
out=$(mktemp -d)
# Alternate: ours, peers, ours, peers (the faster of each side's two runs is kept, per workload).
"$bin" bench --json --repeat "$repeat" > "$out/ours1.json"
(cd bench/peers && "$py" scipy_peer.py 5) > "$out/scipy.json"
(cd bench/peers && "$py" numba_peer.py "$repeat") > "$out/numba.json"
(cd bench/peers && "$py" control_peer.py 3) > "$out/control.json"
"$py" bench/python_speed.py "$bin" "$repeat" > "$out/python.json"
"$bin" bench --json --repeat "$repeat" > "$out/ours2.json"
# The peers a second time, so that each side gets two rounds in alternation (the faster kept).
(cd bench/peers && "$py" scipy_peer.py 5) > "$out/scipy2.json"
(cd bench/peers && "$py" numba_peer.py "$repeat") > "$out/numba2.json"
(cd bench/peers && "$py" control_peer.py 3) > "$out/control2.json"
bench/sweep_threads.sh > /dev/null
"$py" bench/make_table.py "$out" "bench/compare.sh $repeat" > BENCHMARKS.md.new
mv BENCHMARKS.md.new BENCHMARKS.md
echo "wrote BENCHMARKS.md (raw results in $out)"

#!/usr/bin/env bash
# Peak memory (resident set, from the kernel's accounting of each finished child) of the runs
# whose size must not set their memory: a 1e7-time-unit loop without a kept trajectory, the same
# with a streamed CSV, and a 1e5-case sweep with its CSV. Writes bench/memory.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/surge
[ -x "$bin" ] || cargo build --release -p surge-cli
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat > "$tmp/long.toml" <<'TOML'
name = "1e7 time units of the paper's MRAS loop"
[disturbance]
kind = "lag"
target = 0.35
[controller]
kind = "mras"
[run]
t_end = 1e7
[solver]
max_steps = 30000000
TOML
cp examples/scenarios/paper_mras_d035.toml "$tmp/"
cat > "$tmp/sweep.toml" <<'TOML'
# 100,000 paper-loop cases (D x gamma)
base = "paper_mras_d035.toml"
[grid]
"disturbance.target" = { from = 0.30, to = 0.60, points = 1000 }
"controller.gamma" = { from = 0.1, to = 10.0, points = 100 }
TOML
peak() {
  python3 - "$@" <<'PY'
import resource, subprocess, sys, time
t = time.perf_counter()
r = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL)
assert r.returncode == 0, r.returncode
print(f"{resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024:.1f} MB peak, {time.perf_counter() - t:.1f} s")
PY
}
{
  echo "# $(date -u +%F) $(nproc) x $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
  printf '1e7-unit run, no trajectory kept:           '; peak "$bin" run "$tmp/long.toml"
  printf '1e7-unit run, CSV streamed (every 1e5th):   '; peak "$bin" run "$tmp/long.toml" --csv "$tmp/long.csv" --every 100000
  printf '1e5-case sweep with its CSV (2 threads):    '; peak "$bin" sweep "$tmp/sweep.toml" --threads 2 --csv "$tmp/sweep.csv"
  printf '1e4-case sweep with its CSV (2 threads):    '; peak "$bin" sweep examples/scenarios/sweep_w4_10000.toml --threads 2 --csv "$tmp/w4.csv"
} > bench/memory.txt
cat bench/memory.txt

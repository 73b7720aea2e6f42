#!/usr/bin/env bash
# Time the 10,000-case sweep on 1 and 2 threads, three times each; writes bench/sweep_threads.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/surge
[ -x "$bin" ] || cargo build --release -p surge-cli
{
  echo "# $(date -u +%F) $(nproc) x $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
  for n in 1 2 1 2 1 2; do
    printf 'threads %s: ' "$n"
    "$bin" sweep examples/scenarios/sweep_w4_10000.toml --threads "$n" | head -n 1
  done
} > bench/sweep_threads.txt
cat bench/sweep_threads.txt

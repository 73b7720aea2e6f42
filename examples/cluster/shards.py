"""Run a sweep's shards in parallel processes and merge them — the pattern a cluster uses, on
one machine, with concurrent.futures.

    python examples/cluster/shards.py SWEEP.toml N OUT.csv [SURGE_BINARY]
"""

import concurrent.futures
import pathlib
import subprocess
import sys
import tempfile


def run_shard(exe, sweep, k, n, out):
    subprocess.run([exe, "sweep", sweep, "--shard", f"{k}/{n}", "--threads", "1", "--csv", out], check=True)
    return out


def main(sweep, n, out, exe="surge"):
    with tempfile.TemporaryDirectory() as tmp:
        parts = [str(pathlib.Path(tmp) / f"part-{k}.csv") for k in range(1, n + 1)]
        with concurrent.futures.ProcessPoolExecutor() as pool:
            done = list(pool.map(run_shard, [exe] * n, [sweep] * n, range(1, n + 1), [n] * n, parts))
        subprocess.run([exe, "sweep", "merge", out, *done], check=True)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), sys.argv[3], *(sys.argv[4:5] or []))

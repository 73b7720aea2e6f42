"""Speed from Python (needs `pip install ./python`): W2 through `surge.control`, and 1,000
`surge.control` calls against the same 1,000 cases in `surge sweep --threads 1`.

    python bench/python_speed.py SURGE_BINARY REPEAT      (prints one JSON object)
"""
import json
import pathlib
import subprocess
import sys
import tempfile
import time

import surge

exe = sys.argv[1] if len(sys.argv) > 1 else "target/release/surge"
repeat = int(sys.argv[2]) if len(sys.argv) > 2 else 20


def best(f, n):
    f()
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    ts.sort()
    return ts[len(ts) // 2], ts[0]


# W2: the MRAS loop, D = 0.35, gamma = 1, zero start, DOPRI5 rtol 1e-6, atol 1e-9, to t = 30
# (dt = 30: the two end samples only, as the peers return).
w2 = lambda: surge.control("mras", 0.35, gamma=1.0, start="zero", rtol=1e-6, atol=1e-9, dt=30.0)
w2_med, w2_min = best(w2, repeat)

# 1,000 cases: gamma x disturbance, each a whole run with its metrics.
gammas = [0.5 + 0.25 * i for i in range(25)]
targets = [0.30 + 0.0075 * j for j in range(40)]


def thousand():
    for g in gammas:
        for d in targets:
            surge.control("mras", d, gamma=g, dt=30.0)


py_med, py_min = best(thousand, 3)
with tempfile.TemporaryDirectory() as tmp:
    base = pathlib.Path(tmp) / "base.toml"
    base.write_text('[disturbance]\nkind = "lag"\ntarget = 0.35\n[controller]\nkind = "mras"\n')
    sw = pathlib.Path(tmp) / "sweep.toml"
    sw.write_text(
        'base = "base.toml"\n[grid]\n'
        f'"controller.gamma" = {{ from = 0.5, to = {gammas[-1]}, points = 25 }}\n'
        f'"disturbance.target" = {{ from = 0.30, to = {targets[-1]}, points = 40 }}\n'
    )
    secs = []
    for _ in range(4):
        out = subprocess.run([exe, "sweep", str(sw), "--threads", "1", "--json"], capture_output=True, text=True, check=True)
        secs.append(json.loads(out.stdout)["seconds"])
    secs.sort()
print(json.dumps({
    "W2_python": {"median_s": w2_med, "min_s": w2_min},
    "control_x1000_python": {"median_s": py_med, "min_s": py_min},
    "sweep_1000_threads1": {"median_s": secs[len(secs) // 2], "min_s": secs[0]},
}))

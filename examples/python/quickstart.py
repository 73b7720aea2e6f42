"""surge from Python: the surge point, a closed-loop run, and a compressor map with its surge cycle.

    pip install ./python            # from the repository root (needs Rust)
    python examples/python/quickstart.py [OUT_DIR]

Draws two figures with matplotlib when it is installed (it is optional: without it the script
prints the numbers, says so, and exits 0).
"""

import pathlib
import sys

import numpy as np

import surge

root = pathlib.Path(__file__).resolve().parents[2]
out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path(".")

print(f"surge point of the paper's model: phi = {surge.surge_point():.6f}")
run = surge.control(controller="mras", disturbance=0.35, gamma=5.0)
print(f"MRAS, D = 0.35: final y = {run.metrics['final_y']:.6f}, min y = {run.metrics['min_y']:.4f}")

machine = dict(tip_speed=350.0, plenum_volume=4.0, duct_area=0.05, duct_length=3.0)
cmap = surge.Map.from_file(str(root / "examples" / "maps" / "synthetic_centrifugal.map"), machine=machine)
op = cmap.operating_point(8.0)
cycle = op["cycle"]
print(f"map operating point 8.0 kg/s at N = 1: {op['classification']}, surge cycle {cycle['period_s']:.3f} s, "
      f"mass flow amplitude {cycle['mass_flow_amplitude']:.2f} kg/s")

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed: no figures drawn (pip install matplotlib to draw them)")
    sys.exit(0)

fig, ax = plt.subplots(figsize=(8, 4.5))
ax.plot(run.t, run.y, label="measured flow y")
ax.plot(run.t, run.d, label="upstream flow d")
ax.plot(run.t, run.co, label="recycle flow co")
ax.axhline(run.metrics["surge_line"], ls="--", color="crimson", label="surge line")
ax.set_xlabel("time (s)")
ax.set_ylabel("flow (–)")
ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5))
fig.tight_layout()
fig.savefig(out / "quickstart_run.png", dpi=120)

fig, ax = plt.subplots(figsize=(8, 4.5))
for line in cmap.speed_lines:
    ax.plot(line["flow"], line["pressure"], "o-", ms=3, label=f"N = {line['speed']}")
sl = np.array([l["surge"] for l in cmap.speed_lines])
ax.plot(sl[:, 0], sl[:, 1], color="crimson", label="surge line")
orbit = np.array(cycle["orbit"])
ax.plot(orbit[:, 0], orbit[:, 1], color="black", lw=1, label=f"surge cycle ({cycle['period_s']:.2f} s)")
ax.plot([op["flow"]], [op["pressure"]], "s", color="crimson", label="operating point")
ax.set_xlabel("flow (kg/s)")
ax.set_ylabel("pressure ratio (–)")
ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5))
fig.tight_layout()
fig.savefig(out / "quickstart_map.png", dpi=120)
print(f"wrote {out / 'quickstart_run.png'} and {out / 'quickstart_map.png'}")

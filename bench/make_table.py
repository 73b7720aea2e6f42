"""Turn the JSON of `surge bench` and the peers into BENCHMARKS.md (stdout)."""
import datetime
import json
import os
import platform
import subprocess
import sys

d, command = sys.argv[1], sys.argv[2]
load = lambda n: json.load(open(os.path.join(d, n)))
o1, o2 = load("ours1.json"), load("ours2.json")
ours = {k: (o1[k] if o1[k]["min_s"] <= o2[k]["min_s"] else o2[k]) for k in o1}
peers = {}
for n in ["scipy", "numba", "control"]:
    for k, v in load(n + ".json").items():
        if k not in peers or v["min_s"] < peers[k]["min_s"]:
            peers[k] = v
    # The second round, where there is one (bench/compare.sh runs the peers twice).
    if os.path.exists(os.path.join(d, n + "2.json")):
        for k, v in load(n + "2.json").items():
            if v["min_s"] < peers[k]["min_s"]:
                peers[k] = v
pyj = load("python.json") if os.path.exists(os.path.join(d, "python.json")) else {}
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.processor())
nproc = os.cpu_count()


def ms(s):
    return f"{s * 1e3:.3f} ms"


def err(x):
    return "—" if x is None else f"{x:.1e}"


rows = []


def nsfmt(v):
    x = v.get("ns_per_eval", v.get("ns_per_point"))
    return "—" if x is None else f"{x:.1f}"


def verdict(ok):
    return "**met**" if ok else "missed"


def row(work, peer, pk, ok, note="", par=False):
    p = peers.get(pk)
    q = ours.get(ok)
    if not p or not q:
        return
    qt = q["min_s"] if not par else q["threads_all"]["min_s"]
    r = p["min_s"] / qt
    rows.append(f"| {work} | {peer} | {ms(p['min_s'])} | {err(p.get('error'))} | {ms(qt)} | {err(q.get('error'))} | **{r:.3g}×** | {note} |")


row("W1 limit cycle", "scipy solve_ivp RK45", "W1_RK45", "W1", f"{peers.get('W1_RK45', {}).get('rhs_evals', '?')} vs {ours['W1']['rhs_evals']} RHS evals")
row("W1 limit cycle", "scipy solve_ivp DOP853", "W1_DOP853", "W1", "8th order: fewer evals, same tolerances")
row("W2 MRAS loop (events)", "scipy solve_ivp RK45 + events", "W2_RK45", "W2", "valve switches located and restarted in both")
row("W2 MRAS loop", "python-control input_output_response", "W2_python_control", "W2", "no event location in the peer")
nb = peers.get("W2b_numba", {}).get("final")
same = max(abs(a - b) for a, b in zip(nb, ours["W2b"]["final_state"])) if nb and "final_state" in ours.get("W2b", {}) else None
peers.get("W2b_numba", {})["error"] = ours["W2b"]["error"] if same is not None and same < 1e-9 else None
row("W2b fixed-step RK4", "numba @njit RK4", "W2b_numba", "W2b", "same 30,000 steps" + (f"; final states agree to {same:.1e}" if same is not None else ""))
row("W3 map, 10^6 points", "numpy closed form", "W3_numpy", "W3", "one thread")
row("W3 map, 10^6 points", "numba @njit loop", "W3_numba", "W3", "one thread")
row("W3 map, 10^6 points", "numpy closed form", "W3_numpy", "W3", f"ours on {ours['W3']['threads_all']['threads']} threads", par=True)
if pyj:
    p, q = peers["W2_python_control"], pyj["W2_python"]
    rows.append(f"| W2 MRAS loop, called from Python | python-control input_output_response | {ms(p['min_s'])} | {err(p.get('error'))} | {ms(q['min_s'])} | — | **{p['min_s'] / q['min_s']:.3g}×** | `surge.control(...)`: the whole run with its metrics, events and a Run object |")

print(f"""# Benchmarks

Measured {datetime.date.today().isoformat()} on {nproc} × {cpu} (`nproc` = {nproc}), in one run of

    {command}

which builds nothing, runs `surge bench --json` and the peer scripts in `bench/peers/` in two
alternating rounds, ours then theirs, keeping each side's faster round (scipy {subprocess.run([sys.executable, '-c', 'import scipy; print(scipy.__version__)'], capture_output=True, text=True).stdout.strip()}, numba, python-control), and writes this file.
Times are the minimum of the repeats after a warm-up; errors are the largest final-state error
against a tight (rtol 1e-12) reference run of the same implementation.

## Ratios (peer time / our time)

| workload | peer | peer time | peer error | our time | our error | ratio | note |
|---|---|---:|---:|---:|---:|---:|---|
""" + "\n".join(rows) + f"""

## Our workloads

| workload | min | median | RHS evals | ns / eval | error |
|---|---:|---:|---:|---:|---:|
""" + "\n".join(
    f"| {k} | {ms(v['min_s'])} | {ms(v['median_s'])} | {v.get('rhs_evals', '—')} | {nsfmt(v)} | {err(v.get('error'))} |" for k, v in ours.items()
) + f"""

W3 on all threads: {ms(ours['W3']['threads_all']['min_s'])} ({ours['W3']['threads_all']['threads']} threads).
W4 (10,000 closed loops with metrics, all threads): {ms(ours['W4']['min_s'])}. W5 (`surge reproduce`): {ms(ours['W5']['min_s'])}.
W6 (the W1 limit cycle on the paper's cubic sampled as a map: PCHIP speed lines, Moore–Greitzer
extension left of the peak): {ms(ours['W6']['min_s'])}, {ours['W6']['min_s'] / ours['W1']['min_s']:.2f}× W1 in the same run.
W7 (a trip study, three brackets, {ours['W7']['runs']} runs, on the vendor map bigfanc): {ms(ours['W7']['min_s'])} on {ours['W7']['threads']} threads.
W8 (10 s of trip on the standard ESD network): {ms(ours['W8']['min_s'])}, the coupled plant for the same 10 s {ms(ours['W8']['coupled_min_s'])}.

## Targets, judged from the numbers above

| target | measured | verdict |
|---|---|---|
| W1 ≤ 16 ns/eval (portable build) | {ours['W1']['ns_per_eval']:.1f} ns/eval | {verdict(ours['W1']['ns_per_eval'] <= 16)} |
| W1 ≥ 350× scipy RK45 | {peers['W1_RK45']['min_s'] / ours['W1']['min_s']:.0f}× | {verdict(peers['W1_RK45']['min_s'] / ours['W1']['min_s'] >= 350)} |
| W2 ≥ 350× scipy RK45 with events | {peers['W2_RK45']['min_s'] / ours['W2']['min_s']:.0f}× | {verdict(peers['W2_RK45']['min_s'] / ours['W2']['min_s'] >= 350)} |
| W2b ≤ 13 ns/eval | {ours['W2b']['ns_per_eval']:.1f} ns/eval | {verdict(ours['W2b']['ns_per_eval'] <= 13)} |
| W2b ≥ 1.3× numba | {peers['W2b_numba']['min_s'] / ours['W2b']['min_s']:.2f}× | {verdict(peers['W2b_numba']['min_s'] / ours['W2b']['min_s'] >= 1.3)} |
| W3 ≥ 50× numpy, one thread | {peers['W3_numpy']['min_s'] / ours['W3']['min_s']:.0f}× | {verdict(peers['W3_numpy']['min_s'] / ours['W3']['min_s'] >= 50)} |
| W3 ≥ 1.8× more on 2 threads | {ours['W3']['min_s'] / ours['W3']['threads_all']['min_s']:.2f}× | {verdict(ours['W3']['min_s'] / ours['W3']['threads_all']['min_s'] >= 1.8)} |
| W4 < 1 s on 2 cores | {ours['W4']['min_s']:.3f} s | {verdict(ours['W4']['min_s'] < 1)} |
| W5 < 1 s | {ours['W5']['min_s']:.3f} s | {verdict(ours['W5']['min_s'] < 1)} |
| 1,000 `surge.control` calls from Python within 1.5× of `surge sweep --threads 1` on the same cases | {pyj['control_x1000_python']['min_s'] / pyj['sweep_1000_threads1']['min_s']:.2f}× ({ms(pyj['control_x1000_python']['min_s'])} vs {ms(pyj['sweep_1000_threads1']['min_s'])}) | {verdict(pyj['control_x1000_python']['min_s'] / pyj['sweep_1000_threads1']['min_s'] <= 1.5)} |
| W6 (W1 on the cubic sampled as a map) ≤ 2× W1 | {ours['W6']['min_s'] / ours['W1']['min_s']:.2f}× | {verdict(ours['W6']['min_s'] / ours['W1']['min_s'] <= 2)} |
| W7 (trip study on a vendor map) ≤ 1 s on 2 cores | {ours['W7']['min_s']:.3f} s | {verdict(ours['W7']['min_s'] <= 1)} |
| W8 (10 s of trip on the ESD network) ≤ 5× the coupled plant's time | {ours['W8']['ratio']:.2f}× ({ms(ours['W8']['min_s'])} vs {ms(ours['W8']['coupled_min_s'])}) | {verdict(ours['W8']['ratio'] <= 5)} |
""")
print(open("bench/NOTES.md").read())
print("## Sweep timings on 1 and 2 threads (`bench/sweep_threads.sh`, same run)\n\n```")
print(open("bench/sweep_threads.txt").read().rstrip())
print("```")

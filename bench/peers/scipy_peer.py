"""scipy solve_ivp peers for W1 (RK45, DOP853), W2 (RK45 with located valve events), and numpy for W3."""
import math
import sys

import numpy as np
from scipy.integrate import solve_ivp

from common import *

REPEAT = int(sys.argv[1]) if len(sys.argv) > 1 else 5


def f_w1(t, y, counter):
    counter[0] += 1
    phi, psi = y
    return [B * (psi_c(phi) - psi), (phi - G04 * math.copysign(math.sqrt(abs(psi)), psi)) / B]


def w1(method, rtol=1e-6, atol=1e-9):
    c = [0]
    sol = solve_ivp(f_w1, (0.0, 1000.0), Y0_W1, method=method, rtol=rtol, atol=atol, args=(c,))
    return sol.y[:, -1], c[0], sol.t.size - 1


def loop_rhs(mode):
    def f(t, s, counter):
        counter[0] += 1
        x, ym, ymd, s1, s2, s3, k1, k2, k3 = s
        e_t = math.exp(-t)
        d = D * (1.0 - e_t)
        dd = D * e_t
        if mode == 0:  # linear
            co = x
            y = d + co
            u = (k1 * R - k2 * y - k3 * (dd - x / TAU_V)) / (1.0 + k3 / TAU_V)
            ydot = dd + (u - x) / TAU_V
            gate = 1.0
        else:
            co = LO if mode < 0 else HI
            y = d + co
            u = k1 * R - k2 * y - k3 * dd
            ydot = dd
            gate = 0.0
        e = y - ym
        a = -GAMMA * e * gate
        return [(u - x) / TAU_V, ymd, 25.0 * (R - ym) - 8.5 * ymd, (R - s1) / TAU_V, (-y - s2) / TAU_V, (-ydot - s3) / TAU_V, a * s1, a * s2, a * s3]
    return f


def mode_of(x):
    return -1 if x < LO else (1 if x > HI else 0)


def w2(rtol=1e-6, atol=1e-9, method="RK45"):
    c = [0]
    t0, y = 0.0, list(Y0_W2)
    mode = mode_of(y[0])
    steps = 0
    while t0 < 30.0:
        ev_lo = lambda t, s, cnt: s[0] - LO
        ev_hi = lambda t, s, cnt: s[0] - HI
        ev_lo.terminal = True
        ev_hi.terminal = True
        sol = solve_ivp(loop_rhs(mode), (t0, 30.0), y, method=method, rtol=rtol, atol=atol, events=[ev_lo, ev_hi], args=(c,))
        steps += sol.t.size - 1
        if sol.status == 1:
            idx = 0 if sol.t_events[0].size else 1
            te = sol.t_events[idx][0]
            y = list(sol.y_events[idx][0])
            # New mode: crossing a limit while linear leaves it; while saturated enters linear.
            mode = 0 if mode != 0 else (-1 if idx == 0 else 1)
            # Restart just inside the new region: scipy counts a zero at the start as a crossing.
            limit = LO if idx == 0 else HI
            inward = 1.0 if (idx == 0) == (mode == 0) else -1.0
            y[0] = limit + inward * 1e-13
            t0 = te
        else:
            y = list(sol.y[:, -1])
            t0 = 30.0
    return np.array(y), c[0], steps


def w3_numpy(n=1_000_000):
    phi = np.linspace(0.0, 0.8, n + 2)[1:-1]
    x = phi / W - 1.0
    pc = PSI_C0 + H * (1.0 + 1.5 * x - 0.5 * x ** 3)
    slope = 1.5 * H / W * (1.0 - x * x)
    return 0.5 * (B * slope - phi / (2.0 * B * pc))


out = {}
ref1 = w1("DOP853", 1e-12, 1e-14)[0]
for method in ["RK45", "DOP853"]:
    y, evals, steps = w1(method)
    med, mn = timeit(lambda: w1(method), REPEAT)
    out["W1_" + method] = {"median_s": med, "min_s": mn, "rhs_evals": evals, "steps": steps, "error": float(np.max(np.abs(y - ref1)))}
ref2 = w2(1e-12, 1e-14, "DOP853")[0]
y, evals, steps = w2()
med, mn = timeit(lambda: w2(), REPEAT)
out["W2_RK45"] = {"median_s": med, "min_s": mn, "rhs_evals": evals, "steps": steps, "error": float(np.max(np.abs(y - ref2))), "final_y": float(D * (1 - math.exp(-30)) + min(max(y[0], LO), HI))}
r = w3_numpy()
med, mn = timeit(lambda: w3_numpy(), max(REPEAT, 10))
out["W3_numpy"] = {"median_s": med, "min_s": mn, "points": int(r.size)}
emit(out)

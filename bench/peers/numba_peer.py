"""numba-compiled fixed-step RK4 for W2b (h = 1 ms, 30,000 steps; valve mode read off the state)
and W3 (a compiled loop over 10^6 flows): the "compiled Python" peer."""
import math
import sys

import numpy as np
from numba import njit

from common import *

REPEAT = int(sys.argv[1]) if len(sys.argv) > 1 else 20


@njit(cache=False, fastmath=False)
def rhs(t, s, out):
    x, ym, ymd, s1, s2, s3, k1, k2, k3 = s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8]
    e_t = math.exp(-t)
    d = 0.35 * (1.0 - e_t)
    dd = 0.35 * e_t
    if 0.05 <= x <= 0.25:
        y = d + x
        u = (k1 * 0.55 - k2 * y - k3 * (dd - x / 2.0)) / (1.0 + k3 / 2.0)
        ydot = dd + (u - x) / 2.0
        gate = 1.0
    else:
        y = d + (0.05 if x < 0.05 else 0.25)
        u = k1 * 0.55 - k2 * y - k3 * dd
        ydot = dd
        gate = 0.0
    a = -1.0 * (y - ym) * gate
    out[0] = (u - x) / 2.0
    out[1] = ymd
    out[2] = 25.0 * (0.55 - ym) - 8.5 * ymd
    out[3] = (0.55 - s1) / 2.0
    out[4] = (-y - s2) / 2.0
    out[5] = (-ydot - s3) / 2.0
    out[6] = a * s1
    out[7] = a * s2
    out[8] = a * s3


@njit(cache=False)
def rk4(y0, h, n):
    y = y0.copy()
    k1 = np.empty(9); k2 = np.empty(9); k3 = np.empty(9); k4 = np.empty(9); tmp = np.empty(9)
    for i in range(n):
        t = i * h
        rhs(t, y, k1)
        for j in range(9):
            tmp[j] = y[j] + 0.5 * h * k1[j]
        rhs(t + 0.5 * h, tmp, k2)
        for j in range(9):
            tmp[j] = y[j] + 0.5 * h * k2[j]
        rhs(t + 0.5 * h, tmp, k3)
        for j in range(9):
            tmp[j] = y[j] + h * k3[j]
        rhs(t + h, tmp, k4)
        for j in range(9):
            y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
    return y


@njit(cache=False)
def w3(n, out):
    step = 0.8 / (n + 1)
    for i in range(n):
        phi = step * (i + 1)
        x = phi / 0.25 - 1.0
        pc = 0.352 + 0.18 * (1.0 + 1.5 * x - 0.5 * x * x * x)
        slope = 1.5 * 0.18 / 0.25 * (1.0 - x * x)
        out[i] = 0.5 * (0.8 * slope - phi / (2.0 * 0.8 * pc))


y0 = np.array(Y0_W2)
y = rk4(y0, 1e-3, 30000)
med, mn = timeit(lambda: rk4(y0, 1e-3, 30000), REPEAT)
buf = np.empty(1_000_000)
w3(1_000_000, buf)
m3, n3 = timeit(lambda: w3(1_000_000, buf), REPEAT)
emit({"W2b_numba": {"median_s": med, "min_s": mn, "rhs_evals": 120000, "steps": 30000, "final": [float(v) for v in y]},
      "W3_numba": {"median_s": m3, "min_s": n3, "points": 1_000_000}})

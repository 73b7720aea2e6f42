"""python-control peer for W2: the MRAS loop as a NonlinearIOSystem, input_output_response
(solve_ivp RK45 inside; the valve mode read off the state, no event location)."""
import math
import sys

import numpy as np
import control as ct

from common import *

REPEAT = int(sys.argv[1]) if len(sys.argv) > 1 else 3
counter = [0]


def upd(t, s, u_in, params):
    counter[0] += 1
    x, ym, ymd, s1, s2, s3, k1, k2, k3 = s
    e_t = math.exp(-t)
    d = D * (1.0 - e_t)
    dd = D * e_t
    if LO <= x <= HI:
        y = d + x
        u = (k1 * R - k2 * y - k3 * (dd - x / TAU_V)) / (1.0 + k3 / TAU_V)
        ydot = dd + (u - x) / TAU_V
        gate = 1.0
    else:
        y = d + (LO if x < LO else HI)
        u = k1 * R - k2 * y - k3 * dd
        ydot = dd
        gate = 0.0
    a = -GAMMA * (y - ym) * gate
    return [(u - x) / TAU_V, ymd, 25.0 * (R - ym) - 8.5 * ymd, (R - s1) / TAU_V, (-y - s2) / TAU_V, (-ydot - s3) / TAU_V, a * s1, a * s2, a * s3]


sys_ = ct.nlsys(upd, None, inputs=0, outputs=9, states=9, name="mras_loop")
T = np.array([0.0, 30.0])


def run():
    return ct.input_output_response(sys_, T, 0, Y0_W2, solve_ivp_kwargs={"rtol": 1e-6, "atol": 1e-9, "method": "RK45"})


counter[0] = 0
res = run()
evals = counter[0]
y = res.states[:, -1]
ref = ct.input_output_response(sys_, T, 0, Y0_W2, solve_ivp_kwargs={"rtol": 1e-12, "atol": 1e-15, "method": "DOP853"}).states[:, -1]
med, mn = timeit(run, REPEAT)
emit({"W2_python_control": {"median_s": med, "min_s": mn, "rhs_evals": evals, "error": float(np.max(np.abs(y - ref)))}})

"""Shared definitions of the workloads (must match `surge bench`, see BENCHMARKS.md)."""
import json
import math
import sys
import time

B = 0.8
PSI_C0, H, W = 0.352, 0.18, 0.25


def psi_c(phi):
    x = phi / W - 1.0
    return PSI_C0 + H * (1.0 + 1.5 * x - 0.5 * x ** 3)


def dpsi_c(phi):
    x = phi / W - 1.0
    return 1.5 * H / W * (1.0 - x * x)


G04 = 0.4 / math.sqrt(psi_c(0.4))
Y0_W1 = [0.41, 0.6746]

# W2: MRAS loop, D = 0.35, gamma = 1, zero start, r = 0.55, tau_v = 2, tau_d = 1.
R, D, TAU_V, GAMMA, LO, HI = 0.55, 0.35, 2.0, 1.0, 0.05, 0.25
Y0_W2 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 10.0, 10.0, 0.7]  # x, ym, ymd, s1, s2, s3, k1, k2, k3


def timeit(f, repeat):
    f()  # warm-up
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    ts.sort()
    return ts[len(ts) // 2], ts[0]


def emit(obj):
    json.dump(obj, sys.stdout, indent=1)
    sys.stdout.write("\n")

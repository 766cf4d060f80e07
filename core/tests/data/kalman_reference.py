"""Independent reference for the five-state road-input Kalman filter (thesis 5.5).

Builds the quarter car with the road as a fifth state in numpy, as thesis eq 5.60e and 5.61
write it: xr' = k (w - xr), so G = [0 0 0 0 k]^T and Rw is the intensity of w. Solves the
filter Riccati equation with scipy.linalg.solve_continuous_are, and writes P, K and the poles
of A - K C for the DOMAIN.md case (nominal corner, k = 10, Rw = 1, Rv = 0.01) and two more.
Run: bash scripts/references.sh core/tests/data/kalman_reference.py
"""
import json
import pathlib

import numpy as np
from scipy.linalg import solve_continuous_are


def model(ms, mus, ks, bs, kt, k):
    a = np.zeros((5, 5))
    a[0, 1] = 1.0
    a[1] = [-ks / ms, -bs / ms, ks / ms, bs / ms, 0.0]
    a[2, 3] = 1.0
    a[3] = [ks / mus, bs / mus, -(ks + kt) / mus, -bs / mus, kt / mus]
    a[4, 4] = -k
    gamma = np.array([[0.0], [0.0], [0.0], [0.0], [k]])
    c = np.array([[-ks / ms, -bs / ms, ks / ms, bs / ms, 0.0]])
    return a, gamma, c


cases = []
for name, (ms, mus, ks, bs, kt), k, rw, rv in [
    ("domain", (350.0, 45.0, 15000.0, 1100.0, 200000.0), 10.0, 1.0, 0.01),
    ("soft_tyre", (350.0, 45.0, 15000.0, 1100.0, 140000.0), 10.0, 1.0, 0.01),
    ("suv", (520.0, 60.0, 30000.0, 2500.0, 260000.0), 5.0, 0.5, 0.05),
]:
    a, gamma, c = model(ms, mus, ks, bs, kt, k)
    q = gamma @ gamma.T * rw
    p = solve_continuous_are(a.T, c.T, q, np.array([[rv]]))
    kg = p @ c.T / rv
    poles = np.linalg.eigvals(a - kg @ c)
    poles = sorted(poles, key=lambda z: (-abs(z), -z.imag))
    obs = np.vstack([c @ np.linalg.matrix_power(a, i) for i in range(5)])
    cases.append({
        "name": name,
        "params": {"ms_kg": ms, "mus_kg": mus, "ks_n_per_m": ks, "bs_ns_per_m": bs, "kt_n_per_m": kt},
        "k": k, "rw": rw, "rv": rv,
        "P": p.tolist(),
        "K": kg[:, 0].tolist(),
        "closed_loop_poles": [[z.real, z.imag] for z in poles],
        "observability_condition": float(np.linalg.cond(obs)),
    })
out = {"tool": "scipy.linalg.solve_continuous_are", "cases": cases}
path = pathlib.Path(__file__).with_name("kalman_reference.json")
path.write_text(json.dumps(out, indent=1) + "\n")

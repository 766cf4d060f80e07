#!/usr/bin/env python3
"""Independent reference values for the quarter-car model of itpms.

Builds the state-space model from the equations of motion and lets scipy compute the
transfer functions (scipy.signal.ss2tf) and numpy the poles (eigenvalues of A). Writes
quarter_car_reference.json beside this file. Run: python3 quarter_car_reference.py
(needs numpy and scipy from the Python registry).
"""
import json
import pathlib

import numpy as np
import scipy
import scipy.signal

NOMINAL = dict(ms=350.0, mus=45.0, ks=15000.0, bs=1100.0, kt=200000.0)
CASES = {
    "nominal": NOMINAL,
    "kt_half": {**NOMINAL, "kt": 100000.0},
    "ks_half": {**NOMINAL, "ks": 7500.0},
    "bs_half": {**NOMINAL, "bs": 550.0},
    "suv": dict(ms=560.0, mus=62.0, ks=32000.0, bs=2600.0, kt=260000.0),
    "sports": dict(ms=290.0, mus=33.0, ks=45000.0, bs=3200.0, kt=290000.0),
    "overdamped": dict(ms=350.0, mus=45.0, ks=15000.0, bs=20000.0, kt=200000.0),
}


def model(ms, mus, ks, bs, kt):
    a = np.array([
        [0.0, 1.0, 0.0, 0.0],
        [-ks / ms, -bs / ms, ks / ms, bs / ms],
        [0.0, 0.0, 0.0, 1.0],
        [ks / mus, bs / mus, -(ks + kt) / mus, -bs / mus],
    ])
    b = np.array([[0.0], [0.0], [0.0], [kt / mus]])
    c = np.array([
        [-ks / ms, -bs / ms, ks / ms, bs / ms],  # chassis acceleration
        [1.0, 0.0, -1.0, 0.0],  # suspension deflection xs - xus
    ])
    d = np.zeros((2, 1))
    return a, b, c, d


def main():
    out = {"generator": f"scipy {scipy.__version__}, numpy {np.__version__}", "cases": {}}
    for name, p in CASES.items():
        a, b, c, d = model(**p)
        num, den = scipy.signal.ss2tf(a, b, c, d)
        poles = np.linalg.eigvals(a)
        out["cases"][name] = {
            "params": p,
            "den": list(den),
            # ss2tf gives s^4..s^0; itpms prints s^3..s^0 (the s^4 term is zero).
            "num_chassis_accel": list(num[0][1:]),
            "num_suspension_deflection": list(num[1][1:]),
            "num_s4_terms": [num[0][0], num[1][0]],
            "poles": [[z.real, z.imag] for z in poles],
        }
    path = pathlib.Path(__file__).with_name("quarter_car_reference.json")
    path.write_text(json.dumps(out, indent=1, default=float) + "\n")


if __name__ == "__main__":
    main()

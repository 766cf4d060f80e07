"""The Python side of itpms's peer comparison: the same RLS, parameter Kalman filter and
Welch PSD work written plainly with numpy, filterpy and scipy, on the data `itpms-peers gen`
wrote; prints the times and results as JSON."""
import json
import sys
import time

import numpy as np
from filterpy.kalman import KalmanFilter
from scipy.signal import welch


def best_of(runs, f):
    best, out = float("inf"), None
    for _ in range(runs):
        t = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t)
    return best, out


def rls(phi, y, lam=0.99, p0=1000.0):
    theta = np.zeros(4)
    p = np.eye(4) * p0
    for k in range(len(y)):
        x = phi[k]
        px = p @ x
        gain = px / (lam + x @ px)
        theta = theta + gain * (y[k] - x @ theta)
        p = (p - np.outer(gain, px)) / lam
        p = 0.5 * (p + p.T)  # kept symmetric, as itpms does
    return theta


def kalman(phi, y, rw=1e-6, rv=0.01, p0=1000.0):
    kf = KalmanFilter(dim_x=4, dim_z=1)
    kf.x = np.zeros(4)
    kf.P = np.eye(4) * p0
    kf.F = np.eye(4)
    kf.Q = np.eye(4) * rw
    kf.R = np.array([[rv]])
    for k in range(len(y)):
        kf.predict()
        kf.update(y[k], H=phi[k].reshape(1, 4))
    return kf.x.ravel()


def main(directory):
    arx = np.loadtxt(f"{directory}/arx.csv", delimiter=",")
    phi, y = arx[:, :4], arx[:, 4]
    signal = np.loadtxt(f"{directory}/signal.csv")
    rls_s, rls_theta = best_of(1, lambda: rls(phi, y))
    kf_s, kf_theta = best_of(1, lambda: kalman(phi, y))
    welch_s, (_, psd) = best_of(5, lambda: welch(signal, fs=1000.0, nperseg=1024))
    print(json.dumps({
        "rls": {"seconds": rls_s, "theta": rls_theta.tolist()},
        "kalman": {"seconds": kf_s, "theta": kf_theta.tolist()},
        "welch": {"seconds": welch_s, "psd_sum": float(psd.sum()), "bins": len(psd)},
    }))


if __name__ == "__main__":
    main(sys.argv[1])

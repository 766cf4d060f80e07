#!/usr/bin/env bash
# The peer comparison: the RLS, parameter Kalman filter and Welch PSD kernels of itpms
# against the same work written plainly with numpy, filterpy and scipy, on the same data;
# prints each side's time, the ratio and whether the results agree.
#   bash bench/peers/run.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
DIR=target/peers
VENV=target/peers-venv
mkdir -p "$DIR"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install --quiet numpy scipy filterpy
fi
cargo build --quiet --release -p itpms-peers
./target/release/itpms-peers gen "$DIR"
./target/release/itpms-peers run "$DIR" > "$DIR/rust.json"
"$VENV/bin/python" bench/peers/peers.py "$DIR" > "$DIR/python.json"
"$VENV/bin/python" - "$DIR" <<'PY'
import json, sys
d = sys.argv[1]
r = json.load(open(f"{d}/rust.json"))
p = json.load(open(f"{d}/python.json"))
print(f"{'kernel':8} {'Rust':>12} {'Python':>12} {'ratio':>9}  results")
for k in ["rls", "kalman", "welch"]:
    rs, ps = r[k]["seconds"], p[k]["seconds"]
    if k == "welch":
        agree = abs(r[k]["psd_sum"] - p[k]["psd_sum"]) <= 1e-9 * abs(p[k]["psd_sum"]) and r[k]["bins"] == p[k]["bins"]
    else:
        agree = max(abs(a - b) for a, b in zip(r[k]["theta"], p[k]["theta"])) <= 1e-6
    print(f"{k:8} {rs*1e3:10.2f} ms {ps*1e3:10.2f} ms {ps/rs:8.1f}x  {'agree' if agree else 'DIFFER'}")
PY

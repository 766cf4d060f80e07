"""The Python package's speed against the Rust replay: ``Supervisor.run`` over a simulated
hour, and the per-call overhead of ``Supervisor.update(dict)``.

    python python/bench/bench_supervisor.py [--itpms target/release/itpms] [--repeat 3]

Prints the best of ``--repeat`` wall times; docs/benchmarks.md keeps the figures.
"""

import argparse
import os
import subprocess
import tempfile
import time
from pathlib import Path

import itpms

REPO = Path(__file__).resolve().parents[2]


def best(repeat, fn):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--itpms", default=str(REPO / "target" / "release" / "itpms"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--update-rows", type=int, default=50000)
    args = ap.parse_args()
    hour = itpms.simulate("regulation", 3600.0, seed=1, faults=["puncture:fl:-30%@1800s/60s"])
    rows = hour.num_rows
    with tempfile.TemporaryDirectory() as tmp:
        csv = os.path.join(tmp, "hour.csv")
        itpms.simulate_to_file(csv, "regulation", 3600.0, seed=1, faults=["puncture:fl:-30%@1800s/60s"])
        t_run = best(args.repeat, lambda: itpms.Supervisor().run(hour))
        t_replay_py = best(args.repeat, lambda: itpms.replay(csv))
        t_cli = best(args.repeat, lambda: subprocess.run([args.itpms, "replay", csv, "--json"],
                                                          check=True, stdout=subprocess.DEVNULL))
    print(f"a simulated hour: {rows} samples")
    print(f"  Supervisor.run(table)         {t_run:6.3f} s  ({1e6 * t_run / rows:.2f} us/sample)")
    print(f"  itpms.replay(csv)             {t_replay_py:6.3f} s")
    print(f"  itpms replay hour.csv --json  {t_cli:6.3f} s  (the Rust command line)")
    print(f"  Supervisor.run / Rust replay  {t_run / t_cli:6.2f} x")
    n = min(args.update_rows, rows)
    part = hour.slice(0, n)
    dicts = part.to_pylist()

    def updates():
        s = itpms.Supervisor()
        for d in dicts:
            s.update(d)

    t_update = best(args.repeat, updates)
    t_part = best(args.repeat, lambda: itpms.Supervisor().run(part))
    per_update = 1e6 * t_update / n
    per_row = 1e6 * t_part / n
    print(f"Supervisor.update(dict) over {n} samples of {len(part.column_names)} keys:")
    print(f"  {per_update:.2f} us per call; run() {per_row:.2f} us per sample; "
          f"overhead of a call {per_update - per_row:.2f} us")


if __name__ == "__main__":
    main()

"""Replays a folder of recorded drives on a Dask LocalCluster, one drive per task, and
writes one row per drive to Parquet.

    python examples/fleet/replay_folder.py LOGS/ [--dbc F --map F] [--workers 2] [--out rows.parquet]
    python examples/fleet/replay_folder.py LOGS/ --make 40      # first simulate 40 drives into LOGS/
    python examples/fleet/replay_folder.py LOGS/ --speedup      # 1 worker, then 2: time and rows

The same call runs on a real cluster: only the client changes (``Client("scheduler:8786")``),
and the logs must be at the same paths on every worker.
"""

import argparse
import glob
import os
import sys
import time

from dask.distributed import Client, LocalCluster

import itpms
from itpms import fleet

LOG_PATTERNS = ("*.csv", "*.log", "*.asc", "*.blf", "*.mf4")


def make_logs(folder, n, minutes):
    """Simulated drives: the regulation cycle, every third with a puncture on one tyre."""
    os.makedirs(folder, exist_ok=True)
    wheels = ["fl", "fr", "rl", "rr"]
    for k in range(n):
        faults = [f"puncture:{wheels[k % 4]}:-30%@600s/30s"] if k % 3 == 0 else []
        itpms.simulate_to_file(os.path.join(folder, f"drive{k:03}.csv"), "regulation",
                               minutes * 60.0, seed=100 + k, faults=faults)


def replay_on(paths, workers, args):
    """The rows and the wall time of a replay on a LocalCluster of ``workers`` processes."""
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        client.run(lambda: __import__("itpms"))  # workers import the package before timing
        start = time.perf_counter()
        rows = fleet.replay_many(paths, dbc=args.dbc, map=args.map, client=client)
        return rows, time.perf_counter() - start


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder")
    ap.add_argument("--dbc")
    ap.add_argument("--map")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="rows.parquet")
    ap.add_argument("--make", type=int, default=0, help="simulate this many drives into the folder first")
    ap.add_argument("--minutes", type=float, default=15.0, help="length of each simulated drive")
    ap.add_argument("--speedup", action="store_true", help="replay on 1 worker, then on 2, and compare")
    args = ap.parse_args()
    if args.make:
        start = time.perf_counter()
        make_logs(args.folder, args.make, args.minutes)
        print(f"simulated {args.make} drives of {args.minutes:g} min in {time.perf_counter() - start:.1f} s")
    paths = sorted(p for pat in LOG_PATTERNS for p in glob.glob(os.path.join(args.folder, pat)))
    if not paths:
        sys.exit(f"no logs in {args.folder} (try --make 40)")
    if args.speedup:
        one, t1 = replay_on(paths, 1, args)
        two, t2 = replay_on(paths, 2, args)
        same = one.equals(two)
        print(f"{len(paths)} logs: 1 worker {t1:.2f} s, 2 workers {t2:.2f} s, speedup {t1 / t2:.2f}x, "
              f"results identical: {same}")
        rows = two
        if not same:
            sys.exit("the results differ between 1 and 2 workers")
    else:
        rows, t = replay_on(paths, args.workers, args)
        print(f"{len(paths)} logs on {args.workers} workers in {t:.2f} s")
    import pyarrow.parquet as pq

    pq.write_table(rows, args.out)
    lit = [r for r in rows.to_pylist() if r["lamp_s"] is not None]
    errors = [r for r in rows.to_pylist() if r["error"]]
    print(f"{rows.num_rows} drives, {sum(r['samples'] or 0 for r in rows.to_pylist())} samples; "
          f"lamp lit in {len(lit)}; {len(errors)} errors; rows in {args.out}")
    for r in lit:
        print(f"  {os.path.basename(r['path'])}: {r['kind']} {'+'.join(r['wheels'])} at {r['lamp_s']:.1f} s")


if __name__ == "__main__":
    main()

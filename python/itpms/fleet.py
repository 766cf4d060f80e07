"""Fleet-scale replay and simulation campaigns on Dask.

:func:`replay_many` replays one recorded drive per task, :func:`campaign` runs one simulated
scenario per task, over a ``dask.distributed.Client`` (any cluster: nothing but the client
changes), or over local threads when no client is given (each task releases the GIL, so
threads run in parallel). Both gather one row per drive into a pyarrow table and can write
it as Parquet.

The logs (and the DBC file and signal map) must be readable at the same paths on every
worker, as on a shared file system; configurations and vehicle files are read once, here,
and sent with the tasks.

>>> from itpms import fleet
>>> rows = fleet.campaign([{"cycle": "regulation", "duration_s": 60, "seed": 1}])
>>> rows.column("false_alarm").to_pylist()
[False]
"""

from __future__ import annotations

import json
import os
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Callable, Iterable, List, Mapping, Optional, Sequence, Tuple

import pyarrow as pa

from . import ConfigLike, PathLike, VehicleLike, _config, _existing, _itpms, _sim_spec, _vehicle

__all__ = ["campaign", "replay_many"]

_REPLAY_SCHEMA = pa.schema(
    [
        ("path", pa.string()),
        ("samples", pa.int64()),
        ("replayed_s", pa.float64()),
        ("lamp", pa.bool_()),
        ("lamp_s", pa.float64()),
        ("wheels", pa.list_(pa.string())),
        ("kind", pa.string()),
        ("malfunction_s", pa.float64()),
        ("changes", pa.int64()),
        ("detect_s", pa.float64()),
        ("false_alarm", pa.bool_()),
        ("error", pa.string()),
    ]
)

_CAMPAIGN_SCHEMA = pa.schema(
    [
        ("scenario", pa.int64()),
        ("cycle", pa.string()),
        ("duration_s", pa.float64()),
        ("seed", pa.int64()),
        ("faults", pa.list_(pa.string())),
        ("vehicle", pa.string()),
        ("samples", pa.int64()),
        ("driving_h", pa.float64()),
        ("lamp_s", pa.float64()),
        ("detect_s", pa.float64()),
        ("true_wheels", pa.list_(pa.string())),
        ("wheels", pa.list_(pa.string())),
        ("kind", pa.string()),
        ("isolated", pa.bool_()),
        ("false_alarm", pa.bool_()),
        ("malfunction_s", pa.float64()),
        ("error", pa.string()),
    ]
)


def _portable(kind: Optional[str], text: Optional[str]) -> Tuple[Optional[str], Optional[str]]:
    """A configuration or vehicle file read here, so that a worker elsewhere needs no copy."""
    if kind != "file" or text is None:
        return kind, text
    with open(text, encoding="utf-8") as f:
        body = f.read()
    return ("json" if text.lower().endswith(".json") else "toml"), body


def _map(client: Any, fn: Callable[[Any], dict], items: Sequence[Any]) -> List[dict]:
    """``fn`` over ``items``, one task each, in order: on the Dask client, or on local threads."""
    if client is None:
        with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
            return list(pool.map(fn, items))
    futures = client.map(fn, items, pure=False)
    return client.gather(futures)


def _replay_one(task: Tuple[str, Optional[str], Optional[str], tuple, tuple, Optional[dict]]) -> dict:
    path, dbc, map_, config, vehicle, truth = task
    row: dict = {"path": path}
    try:
        changes, status, summary = _itpms.replay([path], dbc, map_, config[0], config[1], vehicle[0], vehicle[1])
    except Exception as e:  # one bad log is a row with its error, not a lost campaign
        row["error"] = str(e)
        return row
    s = json.loads(summary)
    lamp_s = s.get("lamp_first_lit_s")
    row.update(
        samples=s.get("samples"),
        replayed_s=s.get("replayed_s"),
        lamp=s.get("lamp"),
        lamp_s=lamp_s,
        wheels=s.get("wheels") or [],
        kind=s.get("kind"),
        malfunction_s=s.get("malfunction_first_lit_s"),
        changes=len(changes["t"]),
    )
    if truth is not None:
        onset = truth.get("onset_s")
        if onset is None:  # a fault-free drive
            row["false_alarm"] = lamp_s is not None
        else:
            row["false_alarm"] = lamp_s is not None and lamp_s < float(onset)
            if lamp_s is not None and not row["false_alarm"]:
                row["detect_s"] = lamp_s - float(onset)
    return row


def replay_many(
    paths: Iterable[PathLike],
    dbc: Optional[PathLike] = None,
    map: Optional[PathLike] = None,
    config: ConfigLike = None,
    vehicle: VehicleLike = None,
    client: Any = None,
    truth: Optional[Mapping[str, Optional[Mapping[str, Any]]]] = None,
    out: Optional[PathLike] = None,
) -> pa.Table:
    """Replays each log as its own drive, one task per log, and gathers one row per drive:
    ``path``, ``samples``, ``replayed_s``, ``lamp`` (lit at the end), ``lamp_s`` (first lit),
    ``wheels`` and ``kind`` (the finding at the end), ``malfunction_s``, ``changes`` (the
    number of diagnosis changes), and ``error`` (the message, for a log that could not be
    replayed; its other fields are null).

    ``truth`` (optional) maps a path to ``{"onset_s": T}`` for a drive with a tyre fault
    from ``T``, or to ``None`` for a fault-free drive; such rows also have ``false_alarm``
    (a lamp before the onset, or at all) and ``detect_s`` (the lamp's time after the
    onset). ``client``: a ``dask.distributed.Client``, or ``None`` for local threads.
    ``out``: a Parquet file to write the table to. Rows are in the order of ``paths``.
    """
    ck, ct = _portable(*_config(config))
    vk, vt = _portable(*_vehicle(vehicle))
    dbc_path = None if dbc is None else _existing(dbc, "DBC file")
    map_path = None if map is None else _existing(map, "signal map")
    truth = dict(truth or {})
    tasks = []
    for p in paths:
        p = os.fspath(p)
        expected = None
        if p in truth:
            expected = {"onset_s": None} if truth[p] is None else dict(truth[p])
        tasks.append((p, dbc_path, map_path, (ck, ct), (vk, vt), expected))
    rows = _map(client, _replay_one, tasks)
    table = pa.Table.from_pylist(rows, schema=_REPLAY_SCHEMA)
    if out is not None:
        import pyarrow.parquet as pq

        pq.write_table(table, os.fspath(out))
    return table


def _scenario_one(task: Tuple[int, dict, tuple]) -> dict:
    index, sc, config = task
    faults = sc.get("faults") or []
    if isinstance(faults, str):
        faults = [faults]
    row: dict = {
        "scenario": index,
        "cycle": sc.get("cycle"),
        "duration_s": sc.get("duration_s"),
        "seed": sc.get("seed", 1),
        "faults": [str(f) for f in faults],
        "vehicle": None if sc.get("vehicle") is None else str(sc.get("vehicle"))[:200],
    }
    try:
        spec = _sim_spec(sc["cycle"], sc["duration_s"], sc.get("seed", 1), row["faults"], None, sc.get("road_class"))
        spec["vehicle_kind"], spec["vehicle_text"] = _portable(*_vehicle(sc.get("vehicle")))
        result = _itpms.run_scenario(spec, config[0], config[1])
    except KeyError as e:
        row["error"] = f"scenario {index}: no {e.args[0]}"
        return row
    except Exception as e:  # one bad scenario is a row with its error
        row["error"] = f"scenario {index}: {e}"
        return row
    row.update(result)
    return row


def campaign(
    scenarios: Iterable[Mapping[str, Any]],
    client: Any = None,
    config: ConfigLike = None,
    out: Optional[PathLike] = None,
) -> pa.Table:
    """Runs each simulated scenario through the supervisor, one task per scenario, as an
    ECU runs it (snapshots at ignition restarts, resets when the driver presses reset), and
    scores it against the tyre faults it injects.

    A scenario is a dictionary: ``cycle``, ``duration_s``, ``seed`` (default 1), ``faults``
    (specs in the grammar of ``itpms simulate --fault``), ``vehicle`` (as for
    :class:`itpms.Supervisor`) and ``road_class`` (optional). One row per scenario:
    the scenario's fields, ``samples``, ``driving_h``, ``lamp_s`` (the lamp first lit, s),
    ``detect_s`` (driving time from the last tyre fault's completion to the lamp; 0 during
    the ramp), ``true_wheels`` (the deflated tyres), ``wheels`` and ``kind`` (the finding at
    the end), ``isolated``, ``false_alarm`` (a lamp before the first tyre fault, or in a run
    without one), ``malfunction_s``, and ``error`` (for a scenario that could not run).
    ``client``: a ``dask.distributed.Client``, or ``None`` for local threads; ``out``: a
    Parquet file.
    """
    ck, ct = _portable(*_config(config))
    tasks = [(i, dict(sc), (ck, ct)) for i, sc in enumerate(scenarios)]
    rows = _map(client, _scenario_one, tasks)
    table = pa.Table.from_pylist(rows, schema=_CAMPAIGN_SCHEMA)
    if out is not None:
        import pyarrow.parquet as pq

        pq.write_table(table, os.fspath(out))
    return table

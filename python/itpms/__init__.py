"""itpms: indirect tyre-pressure and suspension fault detection, from Python.

The supervisor fuses many detection methods over what a car already puts on its bus (the
four ABS wheel speeds, steering, yaw rate, accelerations, GPS speed) into one diagnosis:
which tyre(s), what kind of fault, how sure, since when, and why. This package is the Rust
library itself, bound with PyO3; tables are pyarrow tables (pandas DataFrames are taken
too).

>>> import itpms
>>> drive = itpms.simulate("regulation", 120.0, seed=1)
>>> drive.column_names[:2]
['time_s', 'wheel_speed_fl_radps']
>>> changes = itpms.Supervisor().run(drive)
>>> True in changes.column("lamp").to_pylist()
False

- :class:`Supervisor`: ``update(sample)`` one sample at a time, ``run(table)`` over a table
  of samples, ``snapshot()`` / ``restore()`` / ``reset()``.
- :func:`simulate`: a simulated drive as a table with the columns of ``itpms simulate``;
  :func:`simulate_to_file` writes it as the CSV or a candump log.
- :func:`decode`: a CAN log (candump, Vector ASC or BLF, ASAM MDF4) decoded with a DBC file.
- :func:`replay`: recorded drives through the supervisor, as ``itpms replay --json``.
- :mod:`itpms.fleet`: many drives or scenarios at once, on a Dask cluster.

Every error of the library is an :class:`ItpmsError` (a ``ValueError``) whose message names
what is wrong; a missing file is a ``FileNotFoundError``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence, Tuple, Union

import pyarrow as pa
import pyarrow.compute as pc

from . import _itpms
from ._itpms import ItpmsError, __version__

__all__ = [
    "ItpmsError",
    "Supervisor",
    "column_names",
    "decode",
    "fleet_vehicle",
    "replay",
    "simulate",
    "simulate_to_file",
    "__version__",
]

#: A configuration: ``None`` (the default detector set), a path to a TOML or JSON file,
#: TOML text, or a dictionary of the same fields.
ConfigLike = Union[None, str, "os.PathLike[str]", Mapping[str, Any]]
#: A vehicle: ``None`` (the configuration's, else the default vehicle), a vehicle file
#: (TOML), TOML text, a dictionary of the same fields, or a fleet variant's number.
VehicleLike = Union[None, int, str, "os.PathLike[str]", Mapping[str, Any]]
#: A table of samples: a pyarrow Table or RecordBatch, a pandas DataFrame, or a dictionary
#: of columns.
TableLike = Any
PathLike = Union[str, "os.PathLike[str]"]

# Columns of ``itpms simulate`` that are flags (0/1), the gear, and the road class.
_FLAGS = frozenset(
    ["brake_active", "abs_active", "esc_active", "door_open", "truth_reset", "truth_ignition_restart"]
)
_ROAD_CLASSES = list("ABCDEFGH")


def _existing(path: PathLike, what: str) -> str:
    p = os.fspath(path)
    if not os.path.isfile(p):
        raise FileNotFoundError(2, f"{what} not found", p)
    return p


def _text_or_file(value: Union[str, "os.PathLike[str]"], what: str) -> Tuple[str, str]:
    """A path (existing file) or a TOML text."""
    if isinstance(value, os.PathLike) or os.path.isfile(value):
        return "file", _existing(value, what)
    if "\n" not in value and "=" not in value:
        # One line without `=` is no TOML: a path to a file that is not there.
        return "file", _existing(value, what)
    return "toml", value


def _config(config: ConfigLike) -> Tuple[str, Optional[str]]:
    if config is None:
        return "default", None
    if isinstance(config, Mapping):
        return "json", json.dumps(config)
    if isinstance(config, (str, os.PathLike)):
        return _text_or_file(config, "configuration")
    raise TypeError(f"config: expected a path, TOML text or a dict, not {type(config).__name__}")


def _vehicle(vehicle: VehicleLike) -> Tuple[Optional[str], Optional[str]]:
    if vehicle is None:
        return None, None
    if isinstance(vehicle, bool):
        raise TypeError("vehicle: expected a fleet variant number, a path, TOML text or a dict, not bool")
    if isinstance(vehicle, int):
        return "fleet", str(vehicle)
    if isinstance(vehicle, Mapping):
        return "json", json.dumps(vehicle)
    if isinstance(vehicle, (str, os.PathLike)):
        return _text_or_file(vehicle, "vehicle file")
    raise TypeError(
        f"vehicle: expected a fleet variant number, a path, TOML text or a dict, not {type(vehicle).__name__}"
    )


def _floats(data: bytes) -> pa.Array:
    """f64 little-endian bytes as a float64 array, NaN as null."""
    arr = pa.Array.from_buffers(pa.float64(), len(data) // 8, [None, pa.py_buffer(data)])
    return pc.if_else(pc.is_nan(arr), pa.scalar(None, pa.float64()), arr)


def _as_table(table: TableLike) -> pa.Table:
    if isinstance(table, pa.Table):
        return table
    if isinstance(table, pa.RecordBatch):
        return pa.Table.from_batches([table])
    if isinstance(table, Mapping):
        return pa.table(dict(table))
    if type(table).__module__.startswith("pandas") and hasattr(table, "columns"):
        return pa.Table.from_pandas(table, preserve_index=False)
    raise TypeError(
        f"samples: expected a pyarrow Table, a pandas DataFrame or a dict of columns, not {type(table).__name__}"
    )


def _column_bytes(name: str, column: Union[pa.ChunkedArray, pa.Array]) -> bytes:
    """A numeric or boolean column as f64 bytes, null as NaN; an error names a column of
    another type."""
    t = column.type
    if not (pa.types.is_integer(t) or pa.types.is_floating(t) or pa.types.is_boolean(t) or pa.types.is_null(t)):
        raise ItpmsError(f"column `{name}`: expected numbers, got {t}")
    arr = pc.fill_null(column.cast(pa.float64()), float("nan"))
    if isinstance(arr, pa.ChunkedArray):
        arr = arr.combine_chunks()
    if len(arr) == 0:
        return b""
    buf = arr.buffers()[1]
    return buf.to_pybytes()[arr.offset * 8 : (arr.offset + len(arr)) * 8]


_CHANGES_SCHEMA = pa.schema(
    [
        ("t", pa.float64()),
        ("lamp", pa.bool_()),
        ("malfunction", pa.bool_()),
        ("wheels", pa.list_(pa.string())),
        ("kind", pa.string()),
        ("confidence", pa.float64()),
        ("contributors", pa.list_(pa.string())),
        ("lost_signals", pa.list_(pa.string())),
    ]
)


def _changes_table(changes: Mapping[str, list]) -> pa.Table:
    return pa.table({f.name: pa.array(changes[f.name], f.type) for f in _CHANGES_SCHEMA}, schema=_CHANGES_SCHEMA)


def column_names() -> list:
    """The columns ``itpms simulate`` writes (and :func:`simulate` returns), in order: the bus
    signals the supervisor reads, then the simulation's ground truth (which it ignores)."""
    return _itpms.column_names()


def fleet_vehicle(n: int) -> dict:
    """Fleet variant ``n`` (0-47): its vehicle file (``toml``), ``half`` (``tuning`` or
    ``test``), ``segment`` and ``sensors`` (the sensor set)."""
    toml, half, segment, sensors = _itpms.fleet_vehicle(n)
    return {"toml": toml, "half": half, "segment": segment, "sensors": sensors}


class Supervisor:
    """The supervisor with its detectors: the fused diagnosis of a car's bus signals.

    ``config``: ``None`` for the default detector set, a path to a configuration file (TOML
    or JSON), TOML text, or a dictionary of the same fields. ``vehicle``: the car the
    detectors are configured for: a vehicle file, TOML text, a dictionary, or a fleet
    variant's number (else the configuration's ``[vehicle]``, else the default vehicle).

    Samples are keyed by the columns of ``itpms simulate`` (:func:`column_names`): a key
    that is missing is a signal the car does not have; ``None`` or NaN is a signal invalid in
    that sample.
    """

    def __init__(self, config: ConfigLike = None, vehicle: VehicleLike = None) -> None:
        ck, ct = _config(config)
        vk, vt = _vehicle(vehicle)
        self._inner = _itpms.Supervisor(ck, ct, vk, vt)

    @property
    def detector_names(self) -> list:
        """The detectors' names, in the supervisor's order."""
        return self._inner.detector_names()

    def update(self, sample: Mapping[str, Any]) -> dict:
        """Feeds one sample; returns the diagnosis: ``t``, ``lamp`` (the tell-tale),
        ``malfunction``, ``finding`` (``None``, or ``kind``, ``wheels``, ``confidence``,
        ``since_s``, ``loss_pct`` with its 90 % interval ``loss_low_pct`` to
        ``loss_high_pct``) and ``contributors`` (the detectors whose evidence is for it)."""
        if not isinstance(sample, dict):
            sample = dict(sample)
        return self._inner.update(sample)

    def diagnosis(self) -> dict:
        """The current diagnosis (as :meth:`update` returns it)."""
        return self._inner.diagnosis()

    def run(self, table: TableLike) -> pa.Table:
        """Feeds every row of a table of samples (the columns :func:`simulate` returns; a
        pyarrow Table, a pandas DataFrame or a dict of columns), in order; returns one row
        per diagnosis change: ``t``, ``lamp``, ``malfunction``, ``wheels``, ``kind``,
        ``confidence``, ``contributors``, ``lost_signals``, as ``itpms replay --json``
        prints them for the same drive. Releases the GIL while it runs."""
        t = _as_table(table)
        names, columns = [], []
        for name in t.column_names:
            column = t.column(name)
            if name == "road_class" and not pa.types.is_floating(column.type):
                continue  # ground truth the supervisor does not read
            names.append(name)
            columns.append(_column_bytes(name, column))
        return _changes_table(self._inner.run_columns(names, columns, t.num_rows))

    def snapshot(self) -> bytes:
        """The supervisor's learned state (checksummed bytes), as an ECU stores it at
        ignition off."""
        return self._inner.snapshot()

    def restore(self, snapshot: bytes) -> None:
        """Restores a :meth:`snapshot` of the same detector set and version; an
        :class:`ItpmsError` names why another is refused (the supervisor is then
        unchanged)."""
        self._inner.restore(bytes(snapshot))

    def reset(self) -> None:
        """The driver's reset after re-inflating to placard: every detector relearns."""
        self._inner.reset()

    def summary(self) -> dict:
        """What the samples so far gave: ``samples``, ``lamp``, ``lamp_first_lit_s``,
        ``replayed_s`` and each detector's share of time available, learning, outside its
        zone, missing a signal or in a data gap (``detectors``)."""
        return json.loads(self._inner.summary())


def _faults(faults: Optional[Sequence[str]]) -> list:
    if faults is None:
        return []
    if isinstance(faults, str):
        return [faults]
    return [str(f) for f in faults]


def _sim_spec(cycle, duration_s, seed, faults, vehicle, road_class=None, road_input=False) -> dict:
    """A simulation as the extension takes it."""
    vk, vt = _vehicle(vehicle)
    return {
        "cycle": str(cycle),
        "duration_s": float(duration_s),
        "seed": int(seed),
        "faults": _faults(faults),
        "vehicle_kind": vk,
        "vehicle_text": vt,
        "road_class": road_class,
        "road_input": bool(road_input),
    }


def simulate(
    cycle: str,
    duration_s: float,
    seed: int = 1,
    faults: Optional[Sequence[str]] = None,
    vehicle: VehicleLike = None,
    road_class: Optional[str] = None,
    road_input: bool = False,
) -> pa.Table:
    """A simulated drive as a table, one row per CAN tick, with the columns the CSV of
    ``itpms simulate`` has (:func:`column_names`): the bus signals (null where a signal is
    invalid or, for ``gps_speed_mps``, where no new fix came), then the ground truth.

    ``cycle``: ``urban``, ``rural``, ``motorway``, ``mountain``, ``winter``, ``rough``,
    ``mixed``, ``regulation`` or ``fmvss138``. ``faults``: specs in the grammar of
    ``itpms simulate --fault``, e.g. ``"puncture:fl:-20%@600s/60s"``. Releases the GIL.
    """
    names, columns = _itpms.simulate(_sim_spec(cycle, duration_s, seed, faults, vehicle, road_class, road_input))
    arrays = []
    for name, data in zip(names, columns):
        arr = _floats(data)
        if name in _FLAGS:
            arr = arr.cast(pa.bool_())
        elif name == "gear":
            arr = arr.cast(pa.int8())
        elif name == "road_class":
            idx = pa.Array.from_buffers(pa.float64(), len(data) // 8, [None, pa.py_buffer(data)])
            arr = pa.DictionaryArray.from_arrays(idx.cast(pa.int8()), pa.array(_ROAD_CLASSES)).cast(pa.string())
        arrays.append(arr)
    return pa.Table.from_arrays(arrays, names=names)


def simulate_to_file(
    path: PathLike,
    cycle: str,
    duration_s: float,
    seed: int = 1,
    faults: Optional[Sequence[str]] = None,
    vehicle: VehicleLike = None,
    road_class: Optional[str] = None,
    format: str = "csv",
    dbc: Optional[PathLike] = None,
    map: Optional[PathLike] = None,
) -> int:
    """Writes a simulated drive as ``itpms simulate --out`` does: the simulator's CSV
    (``format="csv"``) or a candump log of the bus through a DBC file and a signal map
    (``format="candump"``). Returns the ticks written. Releases the GIL."""
    return _itpms.simulate_to_file(
        os.fspath(path),
        _sim_spec(cycle, duration_s, seed, faults, vehicle, road_class),
        format,
        None if dbc is None else _existing(dbc, "DBC file"),
        None if map is None else _existing(map, "signal map"),
    )


def decode(log: PathLike, dbc: PathLike, messages: Optional[Sequence[str]] = None, strict: bool = False) -> pa.Table:
    """A CAN log (candump, Vector ASC or BLF, ASAM MDF4: recognised from its first bytes)
    decoded with a DBC file: one row per frame of a message the DBC knows, with ``t`` (s),
    ``id``, ``message`` and one column per signal (null where the frame's message does not
    carry it; a signal name that two messages share is ``MESSAGE.SIGNAL``). ``messages``
    keeps only those messages. The table holds every decoded value in memory: choose
    ``messages`` for long logs. Releases the GIL."""
    t, ids, msg, message_names, names, columns, _unknown = _itpms.decode(
        _existing(log, "log"),
        _existing(dbc, "DBC file"),
        None if messages is None else [str(m) for m in messages],
        bool(strict),
    )
    message = pa.DictionaryArray.from_arrays(pa.array(msg, pa.int32()), pa.array(message_names, pa.string()))
    arrays = [_floats(t), pa.array(ids, pa.uint32()), message.cast(pa.string())]
    arrays += [_floats(c) for c in columns]
    return pa.Table.from_arrays(arrays, names=["t", "id", "message"] + list(names))


def _logs(log: Union[PathLike, Sequence[PathLike]]) -> list:
    if isinstance(log, (str, os.PathLike)):
        log = [log]
    return [_existing(p, "log") for p in log]


def replay(
    log: Union[PathLike, Sequence[PathLike]],
    dbc: Optional[PathLike] = None,
    map: Optional[PathLike] = None,
    config: ConfigLike = None,
    vehicle: VehicleLike = None,
    state: Optional[PathLike] = None,
    strict: bool = False,
) -> Tuple[pa.Table, dict]:
    """Recorded drives through the supervisor, as ``itpms replay --json``: ``log`` is one
    log or a list of logs that are one drive (CAN logs with ``dbc`` and ``map``, or the CSV
    of ``itpms simulate``). ``state``: the snapshot slots (``STATE.a``, ``STATE.b``) to restore
    before and store after, as over ignition cycles.

    Returns ``(changes, summary)``: one row per diagnosis change (``t``, ``lamp``,
    ``malfunction``, ``wheels``, ``kind``, ``confidence``, ``contributors``,
    ``lost_signals``), and the summary of the replay's last line, with
    ``status_changes`` (each detector's lasting status changes) and ``warnings``
    (malformed lines skipped, at most 100). Releases the GIL."""
    ck, ct = _config(config)
    vk, vt = _vehicle(vehicle)
    changes, status, summary = _itpms.replay(
        _logs(log),
        None if dbc is None else _existing(dbc, "DBC file"),
        None if map is None else _existing(map, "signal map"),
        ck,
        ct,
        vk,
        vt,
        None if state is None else os.fspath(state),
        bool(strict),
    )
    summary = json.loads(summary)
    summary["status_changes"] = [json.loads(s) for s in status]
    return _changes_table(changes), summary

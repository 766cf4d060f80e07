"""Type stub of ``itpms._itpms``, the Rust extension the ``itpms`` package wraps.

Columns cross the boundary as bytes of little-endian f64 values (NaN for null); the
``itpms`` package turns them into pyarrow arrays. Configurations and vehicles are passed as
a kind and a text: ``default``; ``toml`` or ``json`` (the text); ``file`` (a path);
``fleet`` (a variant's number, vehicles only).
"""

from typing import Dict, List, Optional, Tuple, TypedDict

__version__: str

class ItpmsError(ValueError):
    """An error of itpms: bad input named in the message."""

class Supervisor:
    """The supervisor with its detectors, recording diagnosis changes as ``itpms replay``."""

    def __init__(
        self,
        config_kind: str = "default",
        config_text: Optional[str] = None,
        vehicle_kind: Optional[str] = None,
        vehicle_text: Optional[str] = None,
    ) -> None: ...
    def detector_names(self) -> List[str]:
        """The detectors' names, in the supervisor's order."""
    def update(self, sample: Dict[str, object]) -> Dict[str, object]:
        """Feeds one sample keyed by the columns of ``itpms simulate``; the diagnosis."""
    def diagnosis(self) -> Dict[str, object]:
        """The current diagnosis."""
    def run_columns(self, names: List[str], columns: List[bytes], rows: int) -> Dict[str, list]:
        """Feeds ``rows`` samples given as f64 columns; the diagnosis changes as columns.
        Releases the GIL."""
    def snapshot(self) -> bytes:
        """The learned state, checksummed."""
    def restore(self, snapshot: bytes) -> None:
        """Restores a snapshot of the same detector set and version, or raises naming why."""
    def reset(self) -> None:
        """The driver's reset: every detector relearns."""
    def summary(self) -> str:
        """The replay summary so far, as JSON."""

def column_names() -> List[str]:
    """The columns ``itpms simulate`` writes, in order."""

def fleet_vehicle(n: int) -> Tuple[str, str, str, str]:
    """Fleet variant ``n``: its vehicle file (TOML), half, segment and sensor set."""

class SimSpec(TypedDict):
    """A simulation: every key is required (``None`` where optional)."""

    cycle: str
    duration_s: float
    seed: int
    faults: List[str]
    vehicle_kind: Optional[str]
    vehicle_text: Optional[str]
    road_class: Optional[str]
    road_input: bool

def simulate(spec: SimSpec) -> Tuple[List[str], List[bytes]]:
    """A simulated drive: the column names and each column's f64 bytes (the road class as
    its index in ``ABCDEFGH``). Releases the GIL."""

def simulate_to_file(
    path: str, spec: SimSpec, format: str = "csv", dbc: Optional[str] = None, map: Optional[str] = None
) -> int:
    """Writes a simulated drive as the CSV or a candump log; the ticks written."""

def decode(
    log: str, dbc: str, messages: Optional[List[str]] = None, strict: bool = False
) -> Tuple[bytes, List[int], List[int], List[str], List[str], List[bytes], int]:
    """A log decoded: times (f64 bytes), identifiers, message indices, message names, signal
    column names, signal columns (f64 bytes), and the frames of identifiers the DBC does
    not know. Releases the GIL."""

def replay(
    logs: List[str],
    dbc: Optional[str] = None,
    map: Optional[str] = None,
    config_kind: str = "default",
    config_text: Optional[str] = None,
    vehicle_kind: Optional[str] = None,
    vehicle_text: Optional[str] = None,
    state: Optional[str] = None,
    strict: bool = False,
) -> Tuple[Dict[str, list], List[str], str]:
    """Logs replayed as one drive: the diagnosis changes as columns, the status changes (JSON
    lines) and the summary (JSON). Releases the GIL."""

def run_scenario(spec: SimSpec, config_kind: str = "default", config_text: Optional[str] = None) -> Dict[str, object]:
    """One simulated scenario through the supervisor, scored against its tyre faults.
    Releases the GIL."""

"""CAN logs from Python: decoded as independent tools decode them, replayed as
`itpms replay` replays them, bad input named and never a crash."""

import json

import pytest

import itpms
from conftest import SIM_DBC, SIM_MAP, json_lines

KEYS = ["t", "lamp", "malfunction", "wheels", "kind", "confidence", "contributors", "lost_signals"]


def test_replay_of_a_candump_log_is_itpms_replay(cli, puncture_candump):
    want, want_summary = json_lines(cli("replay", puncture_candump, "--dbc", SIM_DBC, "--map", SIM_MAP, "--json"))
    changes, summary = itpms.replay(puncture_candump, SIM_DBC, SIM_MAP)
    assert changes.to_pylist() == [{k: c[k] for k in KEYS} for c in want]
    assert summary["samples"] == want_summary["samples"]
    assert summary["frames"] == want_summary["frames"]
    assert summary["lamp_first_lit_s"] == want_summary["lamp_first_lit_s"]
    assert summary["detectors"] == want_summary["detectors"]
    assert summary["lamp"] and summary["wheels"] == ["fl"]


def test_replay_of_the_csv_is_the_run_of_the_table(puncture_csv, puncture_table):
    changes, summary = itpms.replay(puncture_csv)
    assert changes.equals(itpms.Supervisor().run(puncture_table))
    assert summary["samples"] == puncture_table.num_rows


def test_state_carries_over_ignition_cycles(workdir, puncture_csv):
    state = workdir / "car.state"
    _, first = itpms.replay(puncture_csv, state=state)
    assert first["resumed_from_s"] is None
    _, second = itpms.replay(puncture_csv, state=state)
    assert second["resumed_from_s"] == pytest.approx(first["replayed_s"], abs=1.0)


def test_decode_gives_what_cantools_gives(puncture_candump):
    cantools = pytest.importorskip("cantools")
    can = pytest.importorskip("can")
    table = itpms.decode(puncture_candump, SIM_DBC)
    db = cantools.database.load_file(str(SIM_DBC))
    rows = table.slice(0, 3000).to_pylist()
    with can.CanutilsLogReader(str(puncture_candump)) as reader:
        frames = [m for _, m in zip(range(3000), reader)]
    assert len(rows) == len(frames)
    for row, msg in zip(rows, frames):
        assert row["t"] == pytest.approx(msg.timestamp, abs=1e-6)
        assert row["id"] == msg.arbitration_id
        m = db.get_message_by_frame_id(msg.arbitration_id)
        assert row["message"] == m.name
        for name, value in m.decode(msg.data, decode_choices=False).items():
            assert row[name] == pytest.approx(float(value), rel=1e-9, abs=1e-9), name


def test_decode_keeps_chosen_messages(puncture_candump):
    table = itpms.decode(puncture_candump, SIM_DBC)
    first = table.column("message")[0].as_py()
    only = itpms.decode(puncture_candump, SIM_DBC, messages=[first])
    assert set(only.column("message").to_pylist()) == {first}
    with pytest.raises(itpms.ItpmsError, match="NOPE"):
        itpms.decode(puncture_candump, SIM_DBC, messages=["NOPE"])


def test_a_bad_map_field_is_named(workdir, puncture_candump):
    text = SIM_MAP.read_text()
    bad = workdir / "bad.toml"
    bad.write_text(text.replace("signal = ", "signal = \"NO_SUCH_SIGNAL\" # ", 1))
    with pytest.raises(itpms.ItpmsError, match="NO_SUCH_SIGNAL"):
        itpms.replay(puncture_candump, SIM_DBC, bad)


def test_corrupt_logs_raise_and_never_crash(workdir, puncture_candump):
    blf = workdir / "cut.blf"
    good = (itpms_test_data() / "python_can.blf").read_bytes()
    blf.write_bytes(good[: len(good) // 2])
    with pytest.raises(itpms.ItpmsError, match="BLF at byte"):
        itpms.decode(blf, SIM_DBC)
    junk = workdir / "junk.mf4"
    junk.write_bytes(b"MDF     4.10    " + bytes(range(256)) * 8)
    with pytest.raises(itpms.ItpmsError):
        itpms.replay(junk, SIM_DBC, SIM_MAP)
    strict = workdir / "bad_line.log"
    lines = puncture_candump.read_text().splitlines()[:2000]
    lines.insert(1000, "(1767225600.5) can0 zzz#00")
    strict.write_text("\n".join(lines) + "\n")
    with pytest.raises(itpms.ItpmsError, match="line 1001"):
        itpms.replay(strict, SIM_DBC, SIM_MAP, strict=True)
    _, summary = itpms.replay(strict, SIM_DBC, SIM_MAP)
    assert summary["malformed_lines"] == 1 and "line 1001" in summary["warnings"][0]
    with pytest.raises(FileNotFoundError):
        itpms.replay(workdir / "none.blf", SIM_DBC, SIM_MAP)
    with pytest.raises(itpms.ItpmsError, match="DBC file and a signal map"):
        itpms.replay(puncture_candump)


def itpms_test_data():
    from conftest import REPO

    return REPO / "can" / "tests" / "data" / "logs"

"""The supervisor from Python: the same diagnosis as the command line, sample by sample or
over a table, its state, and bad input named."""

import math

import pyarrow as pa
import pytest

import itpms
from conftest import PUNCTURE, REPO, json_lines

KEYS = ["t", "lamp", "malfunction", "wheels", "kind", "confidence", "contributors", "lost_signals"]


def test_simulate_writes_the_csv_of_the_command_line(cli, workdir, puncture_csv):
    path = workdir / "cli.csv"
    cli("simulate", "--cycle", PUNCTURE["cycle"], "--duration-s", PUNCTURE["duration_s"], "--seed",
        PUNCTURE["seed"], "--fault", PUNCTURE["faults"][0], "--out", path)
    assert path.read_bytes() == puncture_csv.read_bytes()


def test_simulate_has_the_csv_columns_and_types(puncture_table):
    assert puncture_table.column_names == itpms.column_names()
    schema = puncture_table.schema
    assert schema.field("brake_active").type == pa.bool_()
    assert schema.field("gear").type == pa.int8()
    assert schema.field("road_class").type == pa.string()
    assert schema.field("wheel_speed_fl_radps").type == pa.float64()
    # GPS fixes come at 1-10 Hz: most ticks have none (null, an empty CSV cell).
    gps = puncture_table.column("gps_speed_mps")
    assert 0 < gps.null_count < len(gps)
    assert set(puncture_table.column("road_class").to_pylist()) <= set("ABCDEFGH")


def test_run_gives_the_changes_itpms_replay_gives(cli, puncture_table, puncture_csv):
    want, summary = json_lines(cli("replay", puncture_csv, "--json"))
    got = itpms.Supervisor().run(puncture_table).to_pylist()
    assert [{k: c[k] for k in KEYS} for c in want] == got
    # The puncture is found: the lamp lights naming FL.
    lit = [c for c in got if c["lamp"]]
    assert lit and lit[0]["wheels"] == ["fl"] and lit[0]["kind"] == "puncture"
    assert summary["lamp_first_lit_s"] == lit[0]["t"]


def test_run_takes_pandas_and_dicts_alike(puncture_table):
    head = puncture_table.slice(0, 30000)
    want = itpms.Supervisor().run(head)
    assert itpms.Supervisor().run(head.to_pandas()).equals(want)
    assert itpms.Supervisor().run(head.to_pydict()).equals(want)
    # Chunked input (a table of several record batches) is the same drive.
    chunked = pa.Table.from_batches(head.to_batches(max_chunksize=777))
    assert itpms.Supervisor().run(chunked).equals(want)


def test_update_sample_by_sample_is_run_row_by_row(puncture_table):
    head = puncture_table.slice(0, 20000)
    by_rows = itpms.Supervisor()
    last = None
    for row in head.to_pylist():
        last = by_rows.update(row)
    whole = itpms.Supervisor()
    whole.run(head)
    assert last == whole.diagnosis()
    assert set(last) == {"t", "lamp", "malfunction", "finding", "contributors"}
    assert by_rows.snapshot() == whole.snapshot()


def test_a_missing_key_is_a_signal_not_fitted_and_none_an_invalid_one():
    sup = itpms.Supervisor()
    base = {"time_s": 0.0, **{f"wheel_speed_{w}_radps": 80.0 for w in ("fl", "fr", "rl", "rr")}}
    for k in range(600):
        d = sup.update({**base, "time_s": k * 0.01, "yaw_rate_radps": None if k > 300 else 0.0})
    assert d["lamp"] is False and d["finding"] is None
    assert math.isclose(d["t"], 5.99)


def test_snapshot_and_restore_carry_the_learned_state(puncture_table):
    first, second = puncture_table.slice(0, 60000), puncture_table.slice(60000)
    whole = itpms.Supervisor()
    want = whole.run(puncture_table)
    a = itpms.Supervisor()
    a.run(first)
    b = itpms.Supervisor()
    b.restore(a.snapshot())
    got = b.run(second)
    # The restored supervisor lights the lamp as the uninterrupted one does.
    lit = lambda t: [r["t"] for r in t.to_pylist() if r["lamp"]][:1]
    assert lit(got) == lit(want) and lit(got)
    b.reset()
    assert b.snapshot() != a.snapshot()


def test_a_foreign_or_damaged_snapshot_is_refused_naming_why(puncture_table):
    sup = itpms.Supervisor()
    sup.run(puncture_table.slice(0, 5000))
    snap = sup.snapshot()
    damaged = bytearray(snap)
    damaged[len(damaged) // 2] ^= 0xFF
    with pytest.raises(itpms.ItpmsError, match="refused"):
        itpms.Supervisor().restore(bytes(damaged))
    # A configuration with none of its detectors is refused; one with some of them restores
    # those (the others start afresh).
    other = itpms.Supervisor(config={"detector": [{"type": "beta-comparator"}]})
    with pytest.raises(itpms.ItpmsError, match="refused"):
        other.restore(snap)
    fewer = itpms.Supervisor(config={"detector": [{"type": "radius-deviation"}]})
    fewer.restore(snap)


def test_configurations_from_a_file_text_or_dict_and_fleet_vehicles(tmp_path):
    default = REPO / "detectors" / "bundle" / "default.toml"
    names = itpms.Supervisor().detector_names
    assert itpms.Supervisor(config=default).detector_names == names
    assert itpms.Supervisor(config=str(default)).detector_names == names
    assert itpms.Supervisor(config=default.read_text()).detector_names == names
    assert itpms.Supervisor(config={"detector": [{"type": "radius-deviation"}]}).detector_names == ["radius-deviation"]
    assert itpms.Supervisor(vehicle=7).detector_names
    v = itpms.fleet_vehicle(7)
    assert v["half"] in ("tuning", "test") and "[" in v["toml"]
    assert itpms.Supervisor(vehicle=v["toml"]).detector_names
    with pytest.raises(itpms.ItpmsError, match="fleet has variants"):
        itpms.Supervisor(vehicle=480)
    with pytest.raises(itpms.ItpmsError, match="bogus"):
        itpms.Supervisor(config={"detector": [{"type": "bogus"}]})
    with pytest.raises(FileNotFoundError):
        itpms.Supervisor(config=tmp_path / "missing.toml")
    with pytest.raises(TypeError):
        itpms.Supervisor(config=3.5)


def test_bad_samples_raise_naming_the_column(puncture_table):
    sup = itpms.Supervisor()
    with pytest.raises(itpms.ItpmsError, match="time_s"):
        sup.run(puncture_table.drop(["time_s"]))
    with pytest.raises(itpms.ItpmsError, match="wheel_speed_fl"):
        sup.update({"time_s": 0.0, "wheel_speed_fl": 80.0})
    with pytest.raises(itpms.ItpmsError, match="column `steering_wheel_angle_rad`: expected numbers"):
        sup.run(puncture_table.slice(0, 10).set_column(
            5, "steering_wheel_angle_rad", pa.array(["x"] * 10)))
    with pytest.raises(itpms.ItpmsError, match="sample `yaw_rate_radps`: expected a number"):
        sup.update({"time_s": 0.0, "wheel_speed_fl_radps": 80.0, "yaw_rate_radps": "fast"})
    with pytest.raises(itpms.ItpmsError, match="not one `itpms simulate` writes"):
        sup.run(puncture_table.slice(0, 10).append_column("speed", pa.array([1.0] * 10)))
    with pytest.raises(TypeError):
        sup.run([1, 2, 3])


def test_bad_simulations_raise_naming_the_problem():
    with pytest.raises(itpms.ItpmsError, match="fault `puncture:xx"):
        itpms.simulate("urban", 10, faults=["puncture:xx:-20%@1s"])
    with pytest.raises(itpms.ItpmsError, match="cycle"):
        itpms.simulate("moon", 10)
    with pytest.raises(itpms.ItpmsError, match="road_class"):
        itpms.simulate("urban", 10, road_class="Z")

"""Fleet-scale replay and campaigns: the same rows on local threads and on a Dask cluster,
Parquet written, a bad drive a row with its error."""

import pyarrow.parquet as pq
import pytest

import itpms
from itpms import fleet


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("logs")
    paths = []
    for seed in range(4):
        path = folder / f"drive{seed}.csv"
        faults = ["puncture:rr:-30%@900s/30s"] if seed % 2 else []
        itpms.simulate_to_file(path, "regulation", 1200, seed=seed, faults=faults)
        paths.append(str(path))
    return paths


def test_replay_many_on_threads_and_on_a_cluster_agree(logs, tmp_path):
    distributed = pytest.importorskip("distributed")
    truth = {p: ({"onset_s": 900.0} if i % 2 else None) for i, p in enumerate(logs)}
    bad = str(tmp_path / "missing.csv")
    local = fleet.replay_many(logs + [bad], truth=truth, out=tmp_path / "local.parquet")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        remote = fleet.replay_many(logs + [bad], truth=truth, client=client)
    assert remote.equals(local)
    assert pq.read_table(tmp_path / "local.parquet").equals(local)
    rows = local.to_pylist()
    assert [r["path"] for r in rows] == logs + [bad]
    assert "missing.csv" in rows[-1]["error"] and rows[-1]["samples"] is None
    for i, r in enumerate(rows[:-1]):
        assert r["error"] is None and r["samples"] > 0
        assert r["false_alarm"] is False
        if i % 2:
            assert r["wheels"] == ["rr"] and r["detect_s"] > 0


def test_campaign_scores_scenarios(tmp_path):
    scenarios = [
        {"cycle": "regulation", "duration_s": 1200, "seed": 5, "faults": ["puncture:fl+rr:-30%@900s/30s"]},
        {"cycle": "regulation", "duration_s": 900, "seed": 6, "vehicle": 11},
        {"cycle": "regulation", "duration_s": 60, "seed": 7, "faults": ["puncture:xx:-20%@1s"]},
        {"duration_s": 60},
    ]
    table = fleet.campaign(scenarios, out=tmp_path / "c.parquet")
    rows = table.to_pylist()
    assert rows[0]["true_wheels"] == ["fl", "rr"]
    assert rows[0]["isolated"] and rows[0]["detect_s"] is not None and not rows[0]["false_alarm"]
    assert rows[1]["lamp_s"] is None and not rows[1]["false_alarm"] and rows[1]["vehicle"] == "11"
    assert "puncture:xx" in rows[2]["error"]
    assert "no cycle" in rows[3]["error"]
    assert pq.read_table(tmp_path / "c.parquet").equals(table)

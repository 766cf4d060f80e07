"""Shared fixtures: the repository's files, the `itpms` command line to compare with, and
simulated drives written once per session."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

import itpms

REPO = Path(__file__).resolve().parents[2]
SIM_DBC = REPO / "can" / "dbc" / "itpms_sim.dbc"
SIM_MAP = REPO / "can" / "dbc" / "itpms_sim.toml"

#: The puncture drive the comparisons use: 25 min of the regulation cycle, -30 % on FL
#: from 15 min (the radius deviation has learned by then).
PUNCTURE = dict(cycle="regulation", duration_s=1500.0, seed=3, faults=["puncture:fl:-30%@900s/60s"])


def _find_cli() -> str:
    env = os.environ.get("ITPMS_BIN")
    if env:
        return env
    for profile in ("release", "debug"):
        candidate = REPO / "target" / profile / "itpms"
        if candidate.is_file():
            return str(candidate)
    found = shutil.which("itpms")
    if found:
        return found
    subprocess.run(["cargo", "build", "-q", "-p", "itpms-cli"], cwd=REPO, check=True)
    return str(REPO / "target" / "debug" / "itpms")


@pytest.fixture(scope="session")
def cli():
    """Runs the `itpms` command line; returns its stdout."""
    exe = _find_cli()

    def run(*args):
        done = subprocess.run([exe, *map(str, args)], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        return done.stdout

    return run


def json_lines(text):
    """The diagnosis-change lines and the summary of `itpms replay --json`."""
    changes, summary = [], None
    for line in text.splitlines():
        obj = json.loads(line)
        if "summary" in obj:
            summary = obj["summary"]
        elif "lamp" in obj:
            changes.append(obj)
    return changes, summary


@pytest.fixture(scope="session")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("itpms")


@pytest.fixture(scope="session")
def puncture_table():
    return itpms.simulate(**PUNCTURE)


@pytest.fixture(scope="session")
def puncture_csv(workdir):
    path = workdir / "puncture.csv"
    itpms.simulate_to_file(path, **PUNCTURE)
    return path


@pytest.fixture(scope="session")
def puncture_candump(workdir):
    path = workdir / "puncture.log"
    itpms.simulate_to_file(path, **PUNCTURE, format="candump", dbc=SIM_DBC, map=SIM_MAP)
    return path

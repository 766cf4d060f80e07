#!/usr/bin/env bash
# The Python package in a virtual environment of its own.
#
#   bash scripts/python.sh            # create target/py-venv, pip install ./python, run pytest
#   bash scripts/python.sh --install  # only create the environment and install
#
# `pip install ./python` builds the Rust crates from source with maturin (fetched from PyPI
# into pip's build environment): crates.io and PyPI are all a fresh machine needs. The
# environment also gets the test extras (pytest, pandas, dask.distributed) and the
# independent references the tests compare with (cantools, python-can).
# ITPMS_PY_VENV chooses another environment; PYTHON another interpreter (3.10 or newer).
set -euo pipefail
cd "$(dirname "$0")/.."
venv="${ITPMS_PY_VENV:-target/py-venv}"
python="${PYTHON:-python3}"
if [ ! -x "$venv/bin/python" ]; then
  "$python" -m venv "$venv"
fi
"$venv/bin/python" -m pip install -q --upgrade pip
"$venv/bin/python" -m pip install -q "./python[test]" cantools python-can
if [ "${1:-}" = "--install" ]; then
  echo "itpms $("$venv/bin/python" -c 'import itpms; print(itpms.__version__)') installed in $venv"
  exit 0
fi
"$venv/bin/pytest" -q python/tests

#!/usr/bin/env bash
# The independent references the tests compare against: a virtual environment under
# target/ with the reference tools (numpy, scipy, cantools, opendbc, python-can, asammdf), then each reference
# script, which writes its JSON beside itself.
#   bash scripts/references.sh                 # every reference script
#   bash scripts/references.sh core/tests/data/kalman_reference.py
#   bash scripts/references.sh --env             # only the environment (tests call this)
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=target/reference-venv
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
if ! "$VENV/bin/python" -c "import numpy, scipy, cantools, opendbc, can, asammdf" 2>/dev/null; then
  "$VENV/bin/pip" install --quiet numpy scipy cantools opendbc python-can asammdf
fi
if [ "${1:-}" = "--env" ]; then
  exit 0
fi
if [ "$#" -eq 0 ]; then
  set -- core/tests/data/quarter_car_reference.py core/tests/data/discrete_reference.py \
    core/tests/data/kalman_reference.py can/tests/data/make_vectors.py
fi
for script in "$@"; do
  echo "== $script"
  "$VENV/bin/python" "$script"
done

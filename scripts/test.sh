#!/usr/bin/env bash
# The README's test command: install the project with test extras into .venv
# and run every test (fast, slow and browser). Exit non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m venv .venv
. .venv/bin/activate
python -m pip install -q --upgrade pip
python -m pip install -q -e ".[test]"
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
set +e
# two worker processes (the CI machine has 2 cores; every test is single-threaded), one test file
# per worker at a time so module fixtures are built once; a per-test timeout turns a hang into a
# named failure instead of a CI run that never ends
python -m pytest -q -n "${PYTEST_WORKERS:-2}" --dist loadfile --timeout "${PYTEST_TIMEOUT:-1500}" --durations=25 "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then echo "pytest collected no tests: failing" >&2; exit 1; fi
exit "$rc"

#!/usr/bin/env bash
# The README's test command: install the project with test extras into .venv and run every test
# (fast, slow and browser). Exit non-zero on any failure, and on a run that collects no tests.
#
# Two phases on two worker processes (pytest-xdist, one test file per worker at a time so module
# fixtures are built once; every test is single-threaded): first the default tests
# (-m "not slow and not browser", ~4 min on 2 cores), then the slow and browser ones (~25 min).
# Each test runs under a timeout, so a hang fails by name instead of a run that never ends.
# With arguments (`bash scripts/test.sh tests/test_fe_solver.py -k bar`) one pytest run gets them.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m venv .venv
. .venv/bin/activate
python -m pip install -q --upgrade pip
python -m pip install -q -e ".[test]"
# CHOLMOD for the FE (3-4x faster); it builds against Debian's libsuitesparse-dev (.ci/run installs
# it). Without it the FE falls back to SuperLU with the same results, so its failure is not fatal.
if ! python -m pip install -q -e ".[fast]"; then
  echo "note: scikit-sparse (CHOLMOD) did not build (no libsuitesparse-dev?): the FE uses SuperLU" >&2
fi
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
opts=(-q -n "${PYTEST_WORKERS:-2}" --dist loadfile --timeout "${PYTEST_TIMEOUT:-900}" --durations=25)

run() {   # run pytest; exit 5 (no tests collected) counts as a failure
  set +e
  python -m pytest "${opts[@]}" "$@"
  local rc=$?
  set -e
  if [ "$rc" -eq 5 ]; then echo "pytest collected no tests: failing" >&2; rc=1; fi
  return "$rc"
}

if [ "$#" -gt 0 ]; then
  run "$@"
  exit $?
fi
rc1=0; rc2=0
echo "== phase 1: default tests (not slow, not browser)"
WORKBENCH_TEST_DEADLINE= run -m "not slow and not browser" || rc1=$?
echo "== phase 2: slow and browser tests"
run -m "slow or browser" || rc2=$?
echo "== phase 1 exit $rc1, phase 2 exit $rc2"
[ "$rc1" -eq 0 ] && [ "$rc2" -eq 0 ]

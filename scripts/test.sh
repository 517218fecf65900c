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

rerun_crashed() {   # $1: the phase's exit code. A test whose worker process died: print the stacks, run it once more, alone
  local dir="${WORKBENCH_CRASH_DIR:-}"
  [ -n "$dir" ] && [ -s "$dir/crashed.txt" ] || return "$1"
  echo "== worker crash: fault handler output of the workers (stacks of every thread at the crash)"
  if grep -q "Fatal Python error" "$dir"/faulthandler-*.log 2>/dev/null; then
    grep -h -B1 -A60 "Fatal Python error" "$dir"/faulthandler-*.log || true
  else
    echo "(no stacks: the worker was killed by a signal Python cannot catch, e.g. SIGKILL by the OOM killer)"
    echo "(the last test each worker started:)"; for f in "$dir"/faulthandler-*.log; do grep '^-- ' "$f" | tail -1; done
  fi
  if [ "$(sort -u "$dir/failed.txt")" != "$(sort -u "$dir/crashed.txt")" ]; then
    echo "== other tests failed too: no rerun" >&2
    return "$1"
  fi
  if [ -n "${WORKBENCH_TEST_DEADLINE:-}" ] && [ "$(date +%s)" -gt "$WORKBENCH_TEST_DEADLINE" ]; then
    echo "== CI time budget spent: the crashed test is not rerun" >&2
    return "$1"
  fi
  mapfile -t ids < <(sort -u "$dir/crashed.txt")
  echo "== rerunning ${#ids[@]} crashed test(s) once, alone, with no deadline: ${ids[*]}"
  set +e
  WORKBENCH_TEST_DEADLINE= python -m pytest -q -p no:cacheprovider -n 0 --timeout "${PYTEST_TIMEOUT:-900}" "${ids[@]}"
  local rc=$?
  set -e
  return "$rc"
}

if [ "$#" -gt 0 ]; then
  run "$@"
  exit $?
fi
rc1=0; rc2=0
echo "== phase 1: default tests (not slow, not browser)"
export WORKBENCH_CRASH_DIR="$(mktemp -d)"
WORKBENCH_TEST_DEADLINE= run -m "not slow and not browser" || rc1=$?
rerun_crashed "$rc1" && rc1=0 || rc1=$?
echo "== phase 2: slow and browser tests"
export WORKBENCH_CRASH_DIR="$(mktemp -d)"
run -m "slow or browser" || rc2=$?
rerun_crashed "$rc2" && rc2=0 || rc2=$?
echo "== phase 1 exit $rc1, phase 2 exit $rc2"
[ "$rc1" -eq 0 ] && [ "$rc2" -eq 0 ]

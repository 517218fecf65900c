"""Suite-wide pytest hooks.

CI time budget: when the environment variable ``WORKBENCH_TEST_DEADLINE`` holds a Unix time
(seconds), a test that has not started by then is skipped with a reason naming the budget, so a
CI run on a slow or overloaded machine ends inside its hard limit and says which tests it did not
reach, instead of being killed with no report. Unset (the README's command, a developer's run),
every test runs. ``.ci/run`` sets it; the skips are listed by ``-ra`` in the summary.

Worker crashes: when ``WORKBENCH_CRASH_DIR`` names a folder (``scripts/test.sh`` sets it), every
xdist worker writes Python's fault handler output (all threads' stacks on a segfault, abort or
fatal error) to ``faulthandler-<worker>.log`` there, and the controller appends the node id of
every failed test to ``failed.txt`` and of every test whose worker died under it to
``crashed.txt``. ``scripts/test.sh`` prints the logs and reruns a crashed test once, alone, so a
crash is reported with its stacks instead of as a bare "node down".
"""
from __future__ import annotations

import faulthandler
import os
import sys
import time
from pathlib import Path

import pytest

# Each xdist worker compiles into its own numba cache folder. With the default (``__pycache__``
# beside the source, shared by all processes) two workers of a fresh clone compile and write the same
# cache index at once, a known numba race (numba issues #4807, #10128) and a suspect of the two worker
# crashes seen in sessions 7-8 (decisions.md, "A crashed test worker..."). Set before any project module
# imports numba; the jobs' forkserver children inherit it. Outside xdist (a developer's run) nothing changes.
_WORKER = os.environ.get("PYTEST_XDIST_WORKER")
if _WORKER and "numba" not in sys.modules and not os.environ.get("NUMBA_CACHE_DIR"):
    os.environ["NUMBA_CACHE_DIR"] = str(Path(__file__).resolve().parent.parent / ".numba-cache" / _WORKER)

_fault_file = None


def _deadline() -> float | None:
    raw = os.environ.get("WORKBENCH_TEST_DEADLINE", "").strip()
    if not raw:
        return None
    try:
        return float(raw)
    except ValueError as exc:   # a mis-set budget must not silently run unbounded
        raise pytest.UsageError(
            f"WORKBENCH_TEST_DEADLINE={raw!r}: expected a Unix time in seconds (e.g. $(date +%s))"
        ) from exc


def _crash_dir() -> Path | None:
    raw = os.environ.get("WORKBENCH_CRASH_DIR", "").strip()
    if not raw:
        return None
    path = Path(raw)
    path.mkdir(parents=True, exist_ok=True)
    return path


@pytest.hookimpl(trylast=True)   # after pytest's own faulthandler plugin, which writes to stderr
def pytest_configure(config: pytest.Config) -> None:
    global _fault_file
    _deadline()   # validate early, in the controller and in every xdist worker
    folder = _crash_dir()
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    if folder is not None and worker:
        _fault_file = open(folder / f"faulthandler-{worker}.log", "a", buffering=1)
        _fault_file.write(f"== worker {worker} pid {os.getpid()} started {time.ctime()}\n")
        faulthandler.enable(file=_fault_file, all_threads=True)


def pytest_runtest_setup(item: pytest.Item) -> None:
    deadline = _deadline()
    if deadline is not None and time.time() > deadline:
        pytest.skip("CI time budget exhausted before this test started "
                    "(WORKBENCH_TEST_DEADLINE, set by .ci/run)")
    if _fault_file is not None:   # so a crash log says which test it interrupted
        _fault_file.write(f"-- {time.strftime('%H:%M:%S')} {item.nodeid}\n")


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    folder = _crash_dir()
    if folder is None or os.environ.get("PYTEST_XDIST_WORKER") or not report.failed:
        return
    with open(folder / "failed.txt", "a") as f:
        f.write(report.nodeid + "\n")
    if "crashed while running" in str(report.longrepr):
        with open(folder / "crashed.txt", "a") as f:
            f.write(report.nodeid + "\n")

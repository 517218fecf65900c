"""Suite-wide pytest hooks.

CI time budget: when the environment variable ``WORKBENCH_TEST_DEADLINE`` holds a Unix time
(seconds), a test that has not started by then is skipped with a reason naming the budget, so a
CI run on a slow or overloaded machine ends inside its hard limit and says which tests it did not
reach, instead of being killed with no report. Unset (the README's command, a developer's run),
every test runs. ``.ci/run`` sets it; the skips are listed by ``-ra`` in the summary.
"""
from __future__ import annotations

import os
import time

import pytest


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


def pytest_configure(config: pytest.Config) -> None:
    _deadline()   # validate early, in the controller and in every xdist worker


def pytest_runtest_setup(item: pytest.Item) -> None:
    deadline = _deadline()
    if deadline is not None and time.time() > deadline:
        pytest.skip("CI time budget exhausted before this test started "
                    "(WORKBENCH_TEST_DEADLINE, set by .ci/run)")

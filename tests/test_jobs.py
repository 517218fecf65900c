"""Background jobs (issue 6 acceptance): a job that raises, and one that is killed, leave the
runner responsive and report the failure; cancelling stops the job's process; progress and
results come back from the child process."""
from __future__ import annotations

import math
import os
import signal
import time

import pytest

from workbench.jobs import JobRunner, JobState


def square_sum(n, progress=None):
    total = 0
    for i in range(n):
        total += i * i
        progress((i + 1) / n, f"{i + 1}/{n}")
    return {"total": total, "pid": os.getpid()}


def raises(progress=None):
    progress(0.3, "about to fail")
    raise ArithmeticError("diverged: step size underflow at t = 0.12 s")


def dies(progress=None):
    progress(0.1, "dying")
    os.kill(os.getpid(), signal.SIGKILL)


def sleeps(seconds, progress=None):
    progress(0.0, "sleeping")
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        time.sleep(0.05)
        progress((time.monotonic() - t0) / seconds, "sleeping")
    return "woke"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is dead for our purposes
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


@pytest.fixture
def runner():
    r = JobRunner(max_workers=2)
    yield r
    r.shutdown()


def test_result_and_progress_come_back(runner):
    seen = []
    runner.add_listener(lambda j: seen.append((j.state, j.fraction)))
    job = runner.submit(square_sum, 200, name="sum")
    out = job.wait(60)
    assert out["total"] == sum(i * i for i in range(200))
    assert out["pid"] != os.getpid()          # it really ran in another process
    assert job.state is JobState.DONE and job.fraction == 1.0
    fr = [f for s, f in seen if s is JobState.RUNNING]
    assert fr and fr == sorted(fr)            # progress is monotone as sent
    assert seen[-1][0] is JobState.DONE


def test_failures_are_isolated_and_reported(runner):
    bad = runner.submit(raises, name="bad")
    dead = runner.submit(dies, name="dead")
    with pytest.raises(RuntimeError, match="diverged"):
        bad.wait(60)
    assert bad.state is JobState.FAILED and "ArithmeticError" in bad.error
    assert "raises" in bad.traceback
    with pytest.raises(RuntimeError):
        dead.wait(60)
    assert dead.state is JobState.FAILED and "signal 9" in dead.error
    # the runner still works afterwards
    assert runner.submit(square_sum, 10).wait(60)["total"] == 285


def test_cancel_kills_the_process(runner):
    job = runner.submit(sleeps, 60.0, name="long")
    while job.message != "sleeping":
        time.sleep(0.02)
    pid = job.pid
    assert _alive(pid)
    job.cancel(wait=True)
    assert job.state is JobState.CANCELLED
    assert not _alive(pid)
    assert runner.submit(square_sum, 3).wait(60)["total"] == 5


def test_queue_limit_and_cancel_queued():
    r = JobRunner(max_workers=1)
    try:
        a = r.submit(sleeps, 60.0)
        b = r.submit(square_sum, 4)
        while a.state is not JobState.RUNNING:
            time.sleep(0.02)
        assert b.state is JobState.QUEUED        # only one worker
        b.cancel()
        assert b.state is JobState.CANCELLED and b.pid is None
        a.cancel()
        c = r.submit(square_sum, 4)
        assert c.wait(60)["total"] == 14
    finally:
        r.shutdown()


def test_broken_listener_does_not_stop_runner(runner):
    def bad_listener(job):
        raise KeyError("listener bug")
    runner.add_listener(bad_listener)
    assert runner.submit(square_sum, 5).wait(60)["total"] == 30
    assert runner.callback_errors and "listener bug" in runner.callback_errors[0]


def test_bad_arguments_refused():
    with pytest.raises(ValueError, match="max_workers"):
        JobRunner(max_workers=0)

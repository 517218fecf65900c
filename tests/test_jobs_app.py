"""Jobs inside the app (issue 6 acceptance): a job that raises and one whose process is killed
leave the app responsive and report the failure in the GUI; cancelling a DSNM run stops its
process and records no result."""
from __future__ import annotations

import os
import signal
import time

import pytest

from _apputil import copy_examples, wait_until, open_app
from workbench import bridge


def explode(progress=None):
    progress(0.5, "integrating")
    raise FloatingPointError("integration diverged: states became non-finite at t = 0.031 s")


def get_killed(progress=None):
    progress(0.2, "working")
    os.kill(os.getpid(), signal.SIGKILL)


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


@pytest.fixture
def app(tmp_path):
    folder = copy_examples(tmp_path / "sessions")
    a = open_app(folder / "ga10-41-wing.json")
    yield a
    a.stop()


def test_failing_and_killed_jobs_are_reported_and_app_keeps_working(app):
    done = []
    j1 = app.submit(explode, name="exploding job", on_done=done.append)
    wait_until(lambda: j1.finished, "the raising job to end")
    assert j1.state.value == "failed"
    wait_until(lambda: "diverged" in app.job_md.content, "the error in the jobs panel")
    assert "exploding job" in app.job_md.content
    j2 = app.submit(get_killed, name="killed job")
    wait_until(lambda: j2.finished, "the killed job to end")
    assert j2.state.value == "failed" and "signal 9" in j2.error
    wait_until(lambda: "signal 9" in app.job_md.content, "the kill reported in the jobs panel")
    wait_until(lambda: len(done) == 1, "on_done of the failed job")
    # the app still responds: edits are accepted and validated, a new job runs
    n = len(app.wing.layout.placements)
    assert app.wing.add_cj("les", 0.8)
    assert len(app.wing.layout.placements) == n + 1
    assert len(app.session.wing["placements"]) == n + 1
    assert not app.wing.add_cj("les", 0.8)          # on top of the new one: refused with a reason
    assert "overlap" in app.wing.last_error and "overlap" in app.wing.reason.content
    assert len(app.wing.layout.placements) == n + 1


@pytest.mark.skipif(bridge.dsnm_module() is None, reason="solvers.dsnm not in this build")
def test_cancel_dsnm_run_stops_its_process(app):
    app.dsnm.cycles.value = 50
    job = app.dsnm.run()
    wait_until(lambda: job.pid is not None and job.state.value == "running", "the DSNM job to start")
    pid = job.pid
    assert _alive(pid)
    app.dsnm.cancel()
    wait_until(lambda: job.finished, "the DSNM job to end")
    assert job.state.value == "cancelled"
    wait_until(lambda: not _alive(pid), "the job process to be gone")
    assert "dsnm" not in app.session.results
    assert not any(p.suffix == ".npz" for p in (app.store.folder / "results").glob("*"))

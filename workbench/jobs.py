"""Background jobs: heavy work in child processes, with progress, cancel, results, isolation.

``JobRunner.submit(fn, *args, name=..., **kwargs)`` runs ``fn(*args, progress=cb,
**kwargs)`` in its own child process (at most ``max_workers`` at a time; the
rest wait in a queue), where ``cb(fraction, message)`` is a
``solvers.progress.Progress`` that forwards to the parent. ``fn`` must be
importable by module path (a top-level function) and its arguments and result
picklable — this is process-to-process traffic inside the program, never a
user file. A job that raises, diverges (its code raises) or whose process dies
(killed, segfault, out of memory) ends FAILED with the error text; the runner
and the app keep going. ``Job.cancel()`` kills the process (SIGKILL) at once.

The API (submit → Job with state / fraction / message / result / error /
cancel / wait, plus an ``on_update`` callback) is backend-neutral: a Dask
backend can implement the same with ``distributed.Client.submit`` and a
``Variable`` for progress; nothing in the app depends on processes.
"""
from __future__ import annotations

import enum
import itertools
import multiprocessing as mp
import multiprocessing.connection as mpc
import os
import threading
import time
import traceback
from typing import Any, Callable, Optional

__all__ = ["JobState", "Job", "JobRunner"]


class JobState(str, enum.Enum):
    QUEUED = "queued"
    RUNNING = "running"
    DONE = "done"
    FAILED = "failed"
    CANCELLED = "cancelled"

    @property
    def finished(self) -> bool:
        return self in (JobState.DONE, JobState.FAILED, JobState.CANCELLED)


def _child_main(conn, fn, args, kwargs, niceness: int) -> None:
    """Entry point of a job process: run ``fn`` and send ('done', result) or ('error', text)."""
    if niceness:
        try:
            os.nice(niceness)
        except OSError:
            pass
    last = [0.0]

    def progress(fraction: float, message: str = "") -> None:
        now = time.monotonic()
        if now - last[0] >= 0.05 or fraction >= 1.0:
            last[0] = now
            conn.send(("progress", min(1.0, max(0.0, float(fraction))), str(message)))

    try:
        result = fn(*args, progress=progress, **kwargs)
    except BaseException as e:  # report everything; the parent decides
        conn.send(("error", f"{type(e).__name__}: {e}", traceback.format_exc()))
    else:
        try:
            conn.send(("done", result))
        except Exception as e:  # unpicklable result
            conn.send(("error", f"result could not be sent back: {type(e).__name__}: {e}", traceback.format_exc()))
    finally:
        conn.close()


class Job:
    """One unit of background work. Read its fields; call ``cancel`` / ``wait``.

    state: JobState; fraction: progress in [0, 1]; message: last progress text;
    result: the return value when DONE; error: text when FAILED/CANCELLED;
    traceback: child traceback when it raised; exitcode: of the process.
    """

    def __init__(self, runner: "JobRunner", job_id: int, name: str, fn, args, kwargs) -> None:
        self.id = job_id
        self.name = name
        self.state = JobState.QUEUED
        self.fraction = 0.0
        self.message = "queued"
        self.result: Any = None
        self.error: Optional[str] = None
        self.traceback: Optional[str] = None
        self.exitcode: Optional[int] = None
        self.submitted_s = time.monotonic()
        self.started_s: Optional[float] = None
        self.finished_s: Optional[float] = None
        self._runner = runner
        self._call = (fn, args, kwargs)
        self._process: Optional[mp.process.BaseProcess] = None
        self._conn = None
        self._cancel = False
        self._done = threading.Event()

    @property
    def pid(self) -> Optional[int]:
        return None if self._process is None else self._process.pid

    @property
    def finished(self) -> bool:
        return self.state.finished

    def cancel(self, wait: bool = True, timeout: float = 10.0) -> None:
        """Stop the job: a queued job never starts; a running one's process is killed."""
        self._runner._cancel(self)
        if wait:
            self._done.wait(timeout)

    def wait(self, timeout: Optional[float] = None) -> Any:
        """Block until finished; return the result, or raise RuntimeError with the error."""
        if not self._done.wait(timeout):
            raise TimeoutError(f"job {self.name!r} still {self.state.value} after {timeout} s")
        if self.state is not JobState.DONE:
            raise RuntimeError(f"job {self.name!r} {self.state.value}: {self.error}")
        return self.result

    def __repr__(self) -> str:
        return f"Job({self.id}, {self.name!r}, {self.state.value}, {100 * self.fraction:.0f}%)"


class JobRunner:
    """Runs jobs in child processes (``max_workers`` at a time), reports through ``on_update``.

    on_update(job) is called from the runner's monitor thread on every state or
    progress change; exceptions it raises are caught (and kept in
    ``callback_errors``) so a broken listener cannot stop the runner.
    """

    def __init__(self, max_workers: int = 1, on_update: Optional[Callable[[Job], None]] = None,
                 mp_context: str = "forkserver", niceness: int = 5) -> None:
        if not isinstance(max_workers, int) or max_workers < 1:
            raise ValueError(f"max_workers = {max_workers!r} must be an integer >= 1")
        self.max_workers = max_workers
        self.niceness = niceness
        self._ctx = mp.get_context(mp_context)
        if mp_context == "forkserver":
            self._ctx.set_forkserver_preload(["numpy"])
        self._listeners: list[Callable[[Job], None]] = [on_update] if on_update else []
        self.callback_errors: list[str] = []
        self._ids = itertools.count(1)
        self._lock = threading.RLock()
        self._jobs: list[Job] = []
        self._closed = False
        self._wake_r, self._wake_w = self._ctx.Pipe(duplex=False)
        self._thread = threading.Thread(target=self._monitor, name="JobRunner", daemon=True)
        self._thread.start()

    # public ---------------------------------------------------------------
    def add_listener(self, fn: Callable[[Job], None]) -> None:
        self._listeners.append(fn)

    def submit(self, fn: Callable[..., Any], *args: Any, name: str = "", **kwargs: Any) -> Job:
        """Queue ``fn(*args, progress=cb, **kwargs)`` to run in a child process."""
        if self._closed:
            raise RuntimeError("job runner is shut down")
        if not callable(fn):
            raise ValueError(f"fn = {fn!r} is not callable")
        with self._lock:
            job = Job(self, next(self._ids), name or getattr(fn, "__name__", "job"), fn, args, kwargs)
            self._jobs.append(job)
        self._notify(job)
        self._wake()
        return job

    def jobs(self) -> list[Job]:
        with self._lock:
            return list(self._jobs)

    def running(self) -> list[Job]:
        return [j for j in self.jobs() if j.state is JobState.RUNNING]

    def shutdown(self, cancel: bool = True, timeout: float = 10.0) -> None:
        """Cancel (or wait for) every job and stop the monitor thread."""
        for j in self.jobs():
            if cancel:
                j.cancel(wait=False)
        for j in self.jobs():
            j._done.wait(timeout)
        self._closed = True
        self._wake()
        self._thread.join(timeout)

    # internals ------------------------------------------------------------
    def _wake(self) -> None:
        try:
            self._wake_w.send_bytes(b"x")
        except (OSError, ValueError):
            pass

    def _notify(self, job: Job) -> None:
        for fn in list(self._listeners):
            try:
                fn(job)
            except Exception as e:  # isolate the runner from its listeners
                self.callback_errors.append(f"{type(e).__name__}: {e}")

    def _cancel(self, job: Job) -> None:
        with self._lock:
            if job.finished:
                return
            job._cancel = True
            if job.state is JobState.QUEUED:
                self._finish(job, JobState.CANCELLED, "cancelled before it started")
                return
            p = job._process
        if p is not None and p.is_alive():
            p.kill()
        self._wake()

    def _finish(self, job: Job, state: JobState, error: Optional[str] = None) -> None:
        job.state = state
        job.error = error
        job.finished_s = time.monotonic()
        job.message = {JobState.DONE: "done", JobState.FAILED: "failed",
                       JobState.CANCELLED: "cancelled"}[state]
        if state is JobState.DONE:
            job.fraction = 1.0
        if job._conn is not None:
            try:
                job._conn.close()
            except OSError:
                pass
        job._done.set()
        self._notify(job)

    def _start(self, job: Job) -> None:
        fn, args, kwargs = job._call
        parent, child = self._ctx.Pipe(duplex=False)
        p = self._ctx.Process(target=_child_main, args=(child, fn, args, kwargs, self.niceness),
                              name=f"job-{job.id}", daemon=True)
        try:
            p.start()
        except Exception as e:
            parent.close()
            child.close()
            self._finish(job, JobState.FAILED, f"could not start process: {type(e).__name__}: {e}")
            return
        child.close()
        job._process, job._conn = p, parent
        job.state = JobState.RUNNING
        job.started_s = time.monotonic()
        job.message = "started"
        self._notify(job)

    def _drain(self, job: Job) -> None:
        """Read every pending message of ``job``."""
        conn = job._conn
        while True:
            try:
                if conn is None or conn.closed or not conn.poll():
                    return
                msg = conn.recv()
            except (EOFError, OSError):
                conn.close()
                return
            except Exception as e:  # a result that cannot be unpickled here
                job.traceback = traceback.format_exc()
                job.error = f"result could not be read: {type(e).__name__}: {e}"
                job._final = ("error", job.error, job.traceback)
                return
            kind = msg[0]
            if kind == "progress":
                job.fraction, job.message = msg[1], msg[2]
                self._notify(job)
            else:
                job._final = msg

    def _reap(self, job: Job) -> None:
        p = job._process
        p.join(5)
        job.exitcode = p.exitcode
        self._drain(job)
        final = getattr(job, "_final", None)
        if job._cancel:
            self._finish(job, JobState.CANCELLED, "cancelled by the user; its process was stopped")
        elif final is not None and final[0] == "done":
            job.result = final[1]
            self._finish(job, JobState.DONE)
        elif final is not None and final[0] == "error":
            job.traceback = final[2]
            self._finish(job, JobState.FAILED, final[1])
        else:
            code = p.exitcode
            how = f"killed by signal {-code}" if code is not None and code < 0 else f"exited with code {code}"
            self._finish(job, JobState.FAILED, f"the job's process {how} without a result")
        try:
            p.close()
        except ValueError:
            pass

    def _monitor(self) -> None:
        while not self._closed:
            with self._lock:
                running = [j for j in self._jobs if j.state is JobState.RUNNING]
                queued = [j for j in self._jobs if j.state is JobState.QUEUED]
                for j in queued[: max(0, self.max_workers - len(running))]:
                    self._start(j)
                running = [j for j in self._jobs if j.state is JobState.RUNNING]
            waitables: list = [self._wake_r]
            for j in running:
                waitables.append(j._process.sentinel)
                if not j._conn.closed:
                    waitables.append(j._conn)
            try:
                ready = mpc.wait(waitables, timeout=0.5)
            except OSError:
                ready = []
            if self._wake_r in ready:
                try:
                    while self._wake_r.poll():
                        self._wake_r.recv_bytes()
                except (EOFError, OSError):
                    pass
            for j in running:
                if j._conn in ready:
                    self._drain(j)
                if j._process.sentinel in ready or not j._process.is_alive():
                    with self._lock:
                        self._reap(j)

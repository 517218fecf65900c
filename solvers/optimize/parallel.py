"""Where evaluations run: serial, a local process pool (default), or a Dask cluster.

Every executor returns results **in submission order**, so the archive is written
in the same order — and is identical — whichever runs the work. Workers rebuild the
evaluator from ``(family, params)`` (``families.evaluate_design``); nothing the user
wrote is pickled.
"""
from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Iterator, Mapping, Sequence

from .families import evaluate_design

__all__ = ["Executor", "make_executor"]


class Executor:
    """Serial executor; base class. ``map(family, params, inputs_list, on_result=None)`` yields
    result dicts in order; ``on_result(i, result)`` is called as soon as result i exists (in
    completion order, possibly on another thread), so an evaluation cache keeps every
    finished result even when the study is killed before consuming it."""

    kind = "serial"
    workers = 1

    def map(self, family: str, params: Mapping[str, Any], inputs: Sequence[Mapping[str, float]],
            on_result=None) -> Iterator[dict]:
        for i, x in enumerate(inputs):
            res = evaluate_design(family, params, x)
            if on_result is not None:
                on_result(i, res)
            yield res

    def close(self) -> None:
        pass

    def __enter__(self) -> "Executor":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class PoolExecutor(Executor):
    """A local process pool (spawned workers, ``workers`` processes)."""

    kind = "pool"

    def __init__(self, workers: int):
        self.workers = workers
        self._pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))

    def map(self, family, params, inputs, on_result=None):
        futs = [self._pool.submit(evaluate_design, family, dict(params), dict(x)) for x in inputs]
        if on_result is not None:
            for i, f in enumerate(futs):
                f.add_done_callback(lambda f, i=i: f.exception() is None and on_result(i, f.result()))
        return (f.result() for f in futs)

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


class DaskExecutor(Executor):
    """A Dask distributed cluster at ``address`` (e.g. ``tcp://host:8786``)."""

    kind = "dask"

    def __init__(self, address: str):
        from distributed import Client
        try:
            self._client = Client(address, timeout="20s")
        except OSError as e:
            raise ValueError(f"dask = {address!r}: cannot reach a Dask scheduler there ({e})") from None
        self.workers = max(1, len(self._client.scheduler_info().get("workers", {})))

    def map(self, family, params, inputs, on_result=None):
        n = len(inputs)
        futs = self._client.map(evaluate_design, [family] * n, [dict(params)] * n, [dict(x) for x in inputs],
                                pure=False)
        if on_result is not None:
            for i, f in enumerate(futs):
                f.add_done_callback(lambda f, i=i: f.status == "finished" and on_result(i, f.result()))
        for f in futs:
            yield f.result()

    def close(self) -> None:
        self._client.close()


def make_executor(workers: int | None = None, dask: str | None = None) -> Executor:
    """Dask if an address is given; else a process pool of ``workers`` (default: CPU count); 1 = serial."""
    if dask:
        return DaskExecutor(dask)
    if workers is None:
        workers = os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers = {workers!r} must be an integer >= 1")
    return Executor() if workers == 1 else PoolExecutor(workers)

"""Evaluation cache shared across studies and reruns (issue 17; append-only JSON lines).

A model result depends on the family, its solver version, the family parameters
(for the FE families: mesh level ``size_mm``/``hinge_size_mm``/``gap_size_mm``, load
case, moments, increments, gap, backend) and the design inputs. The cache key is the
SHA-256 of that tuple written as canonical JSON (sorted keys; floats as Python's
shortest round-trip repr, so equal keys mean bit-equal inputs). Line 1 is a header
``{"type": "header", "schema": "evalcache/1"}``; every other line one result::

    {"type": "result", "key": str, "family": str, "version": str, "params": {...},
     "inputs": {...}, "status": "ok" | "failed", "outputs": {...} | null,
     "error": str | null, "time_s": float}

Lines are written whole and flushed the moment a result arrives (from whichever
worker finishes first, before the study consumes results in order), so a killed
study loses no finished evaluation; reading skips torn or foreign lines (counted in
``problems``). Only ``ok`` results and deterministic failures (the model's own
``ValueError`` / ``ArithmeticError``: invalid geometry, FE non-convergence) are kept;
anything else (a worker lost, an import error) is evaluated again next time.
Nothing is pickled: the file is plain JSON, readable by any tool.
"""
from __future__ import annotations

import hashlib
import json
import os
import threading
from pathlib import Path
from typing import Any, Mapping

from .archive import ArchiveWriter

__all__ = ["EvalCache", "cache_key", "DETERMINISTIC_ERRORS"]

#: error-type prefixes (``evaluate_design``'s "Type: message") that a rerun would repeat
DETERMINISTIC_ERRORS = ("ValueError", "ArithmeticError")


def cache_key(family: str, version: str, params: Mapping[str, Any], inputs: Mapping[str, float]) -> str:
    """SHA-256 hex of the canonical JSON of (family, version, params, inputs)."""
    doc = json.dumps({"family": family, "version": version, "params": params,
                      "inputs": {k: float(v) for k, v in inputs.items()}},
                     sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(doc.encode("utf-8")).hexdigest()


class EvalCache:
    """The cache file at ``path``: ``get(key)`` → result dict or None; ``put(...)`` appends.

    Thread-safe (results arrive on pool / Dask callback threads). ``hits`` and
    ``stored`` count lookups served and results written by this process.
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self._lock = threading.Lock()
        self._results: dict[str, dict] = {}
        self.problems = 0
        self.hits = 0
        self.stored = 0
        ends = True
        if self.path.exists():
            raw = self.path.read_bytes()
            ends = raw.endswith(b"\n") or not raw
            for line in raw.split(b"\n"):
                if not line:
                    continue
                try:
                    rec = json.loads(line.decode("utf-8"))
                except (UnicodeDecodeError, json.JSONDecodeError):
                    self.problems += 1
                    continue
                if not isinstance(rec, dict) or rec.get("type") == "header":
                    continue
                if rec.get("type") != "result" or not isinstance(rec.get("key"), str) \
                        or rec.get("status") not in ("ok", "failed"):
                    self.problems += 1
                    continue
                self._results.setdefault(rec["key"], rec)       # the first result of a key wins
        self._writer = ArchiveWriter(self.path, {"type": "header", "schema": "evalcache/1"}, ends)

    def __len__(self) -> int:
        return len(self._results)

    def get(self, key: str) -> dict | None:
        """The cached result ``{"status", "outputs", "error", "time_s"}`` of ``key``, or None."""
        with self._lock:
            rec = self._results.get(key)
            if rec is None:
                return None
            self.hits += 1
            return {"status": rec["status"], "outputs": rec["outputs"], "error": rec["error"],
                    "time_s": float(rec.get("time_s", 0.0))}

    def put(self, key: str, family: str, version: str, params: Mapping[str, Any],
            inputs: Mapping[str, float], result: Mapping[str, Any]) -> bool:
        """Append one result (ok, or a deterministic failure); False if not cacheable or known."""
        status, err = result.get("status"), result.get("error") or ""
        if status != "ok" and not (status == "failed" and err.startswith(DETERMINISTIC_ERRORS)):
            return False
        rec = {"type": "result", "key": key, "family": family, "version": version, "params": dict(params),
               "inputs": {k: float(v) for k, v in inputs.items()}, "status": status,
               "outputs": result.get("outputs"), "error": result.get("error"),
               "time_s": float(result.get("time_s", 0.0))}
        with self._lock:
            if key in self._results:
                return False
            self._writer.append(rec)
            self._results[key] = rec
            self.stored += 1
        return True

    def close(self) -> None:
        with self._lock:
            self._writer.close()

    def __enter__(self) -> "EvalCache":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

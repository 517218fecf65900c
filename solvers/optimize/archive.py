"""Append-only on-disk archive of every evaluation (JSON lines; GAIT, §2.5, App. B).

Line 1 is a header ``{"type": "header", "schema": "archive/1", ...}``; every other
line is one record::

    {"type": "eval", "id": int, "gen": int, "slot": int, "inputs": {name: value},
     "outputs": {name: value} | null, "F": [..] | null, "penalty": Ω | null,
     "cv": float, "status": "ok" | "failed" | "infeasible" | "duplicate" | "screened",
     "source": id | null, "error": str | null, "time_s": float,
     "finished_utc": str, "seed": int}

Each line is written whole with one ``write`` + flush (fsync at least every second
and at every generation's end), so a killed run leaves
at most one partial last line. Reading never trusts a line: corrupt or partial lines
are reported (line number and reason) and skipped, the intact records are kept.
Nothing is unpickled or evaluated. ``duplicate`` records reuse the outputs of
record ``source`` without evaluating; ``infeasible`` ones broke a linear/nonlinear
constraint and were never sent to the model. ``screened`` records (multi-fidelity
studies) hold a low-fidelity result (coarse mesh) that steered the search but is not
a reported result: only ``ok`` records enter the APOF, so a screened design is shown
as Pareto-optimal only after its confirmation run (a later ``ok`` record with
``"fidelity": "confirm"`` and ``"screened_id"``). Records may carry ``"cached": true``
(the result came from the evaluation cache, ``cache.py``).
"""
from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

__all__ = ["ArchiveProblem", "ArchiveContents", "read_archive", "ArchiveWriter", "STATUSES"]

STATUSES = ("ok", "failed", "infeasible", "duplicate", "screened")
_REQUIRED = {"id": int, "gen": int, "slot": int, "inputs": dict, "status": str, "seed": int}


@dataclass(frozen=True)
class ArchiveProblem:
    """A line of the archive that could not be used (1-based line number, reason)."""

    line: int
    reason: str


@dataclass
class ArchiveContents:
    header: dict | None
    records: list[dict]
    problems: list[ArchiveProblem] = field(default_factory=list)
    ends_with_newline: bool = True

    def message(self) -> str:
        """A clear, human message about corrupt/partial lines (empty if none)."""
        if not self.problems:
            return ""
        head = ", ".join(f"line {p.line}: {p.reason}" for p in self.problems[:5])
        more = f" (and {len(self.problems) - 5} more)" if len(self.problems) > 5 else ""
        return (f"archive has {len(self.problems)} unusable line(s) — {head}{more}; "
                f"{len(self.records)} intact record(s) kept")


def _check_record(rec: Any, names: list[str] | None) -> str | None:
    if not isinstance(rec, dict):
        return "not a JSON object"
    if rec.get("type") != "eval":
        return f"type = {rec.get('type')!r}, expected 'eval'"
    for k, t in _REQUIRED.items():
        if k not in rec:
            return f"field {k!r} missing"
        if not isinstance(rec[k], t) or (t is int and isinstance(rec[k], bool)):
            return f"field {k!r} = {rec[k]!r} is not {t.__name__}"
    if rec["status"] not in STATUSES:
        return f"status = {rec['status']!r} not one of {list(STATUSES)}"
    if names is not None and list(rec["inputs"]) != names:
        return f"inputs {list(rec['inputs'])} do not match the study variables {names}"
    for v in rec["inputs"].values():
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
            return f"input value {v!r} is not a finite number"
    if rec["status"] in ("ok", "duplicate", "screened"):
        if not isinstance(rec.get("outputs"), dict) or not isinstance(rec.get("F"), list):
            return "an ok/duplicate/screened record needs outputs and F"
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in rec["F"]):
            return "F has a non-finite or non-numeric value"
    return None


def read_archive(path: str | os.PathLike) -> ArchiveContents:
    """Read an archive, keeping every intact record and listing every bad line."""
    path = Path(path)
    if not path.exists():
        return ArchiveContents(None, [], [])
    raw = path.read_bytes()
    ends = raw.endswith(b"\n") or not raw
    lines = raw.split(b"\n")
    if lines and lines[-1] == b"":
        lines = lines[:-1]
    header, records, problems = None, [], []
    names = None
    seen_ids: set[int] = set()
    for i, b in enumerate(lines, start=1):
        partial = (i == len(lines) and not ends)
        try:
            obj = json.loads(b.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as e:
            why = "partial last line (the run was interrupted while writing)" if partial else f"not valid JSON ({e})"
            problems.append(ArchiveProblem(i, why))
            continue
        if isinstance(obj, dict) and obj.get("type") == "header":
            if header is None and i == 1:
                header = obj
                names = list(obj.get("variables", [])) or None
            else:
                problems.append(ArchiveProblem(i, "unexpected second header"))
            continue
        why = _check_record(obj, names)
        if why is None and obj["id"] in seen_ids:
            why = f"id {obj['id']} repeated"
        if why is None and partial:
            why = "last line lacks its newline (interrupted write)"
        if why is not None:
            problems.append(ArchiveProblem(i, why))
            continue
        seen_ids.add(obj["id"])
        records.append(obj)
    return ArchiveContents(header, records, problems, ends)


class ArchiveWriter:
    """Appends records; each line written whole and fsynced (append-only, never rewritten)."""

    def __init__(self, path: str | os.PathLike, header: dict | None = None, ends_with_newline: bool = True,
                 fsync_every_s: float = 1.0):
        self.fsync_every_s = fsync_every_s
        self._last_sync = time.monotonic()
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        new = not self.path.exists() or self.path.stat().st_size == 0
        self._fh = open(self.path, "ab")
        if not new and not ends_with_newline:
            # a killed run left a partial line: close it so it stays a separate, detectable line
            self._write_raw(b"\n")
        if new and header is not None:
            self.append(header)

    def _write_raw(self, data: bytes) -> None:
        self._fh.write(data)
        self._fh.flush()              # in the OS now: survives a killed process
        if time.monotonic() - self._last_sync >= self.fsync_every_s:
            self.sync()

    def sync(self) -> None:
        """fsync to disk (survives a power cut); done at least every ``fsync_every_s``."""
        if not self._fh.closed:
            os.fsync(self._fh.fileno())
            self._last_sync = time.monotonic()

    def append(self, record: dict) -> None:
        self._write_raw((json.dumps(record, allow_nan=False, separators=(",", ":")) + "\n").encode("utf-8"))

    def extend(self, records: Iterable[dict]) -> None:
        for r in records:
            self.append(r)

    def close(self) -> None:
        if not self._fh.closed:
            self.sync()
            self._fh.close()

    def __enter__(self) -> "ArchiveWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

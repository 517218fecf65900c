"""Safe file I/O shared by studies, sessions and results: atomic writes, confined paths.

No saved work is lost: files are written to a temporary sibling, fsynced and
renamed over the target (atomic on POSIX). User-given names are confined to
their folder. Nothing here unpickles or evals.
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from geometry.fileio import atomic_write_bytes

__all__ = ["atomic_write_bytes", "atomic_write_text", "atomic_write_json", "confined_path", "read_json"]


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write UTF-8 text atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Write JSON (indented, NaN refused) atomically."""
    return atomic_write_text(path, json.dumps(obj, indent=2, allow_nan=False) + "\n")


def read_json(path: str | os.PathLike) -> Any:
    """Read a JSON file; errors name the file and the line/column of a syntax error."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValueError(f"file {str(path)!r} does not exist") from None
    except UnicodeDecodeError as e:
        raise ValueError(f"file {str(path)!r} is not UTF-8 text ({e})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise ValueError(f"file {str(path)!r} is not valid JSON: {e.msg} at line {e.lineno}, column {e.colno}") from None


def confined_path(folder: str | os.PathLike, name: str | os.PathLike) -> Path:
    """Resolve ``name`` inside ``folder``; refuse anything that escapes it (.., absolute, symlinks)."""
    base = Path(folder).resolve()
    candidate = (base / name).resolve()
    if candidate != base and base not in candidate.parents:
        raise ValueError(f"path {str(name)!r} is outside the allowed folder {str(base)!r}")
    return candidate

"""Session files: one versioned JSON document (schema ``"session/1"``) per workbench state.

A session holds every parameter (the CCM design as ``CCMDesign``'s dict in SI
units, the wing as ``WingLayout.to_dict()``), the chosen presets, DSNM run
settings, job results *by reference* (files in ``results/`` beside the session
file) and camera/UI choices. Nothing is pickled or eval'ed; files are parsed as
strict JSON (NaN/Infinity refused), migrated to the current version by
registered hooks, checked against a JSON schema (errors name the field), then
checked in depth by the owning value classes. Writes are atomic. Every path a
user gives is confined to the sessions folder.

Layout of the sessions folder::

    sessions/NAME.json                 a session
    sessions/results/STEM-KEY.npz      results referenced by NAME.json
    sessions/.autosave/NAME.json       autosave of NAME.json (never overwrites it)
"""
from __future__ import annotations

import copy
import json
import math
import os
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Callable, Mapping

import jsonschema

from solvers.io import atomic_write_json, confined_path

__all__ = [
    "SCHEMA_ID", "SESSION_SCHEMA", "Session", "SessionStore", "MIGRATIONS", "register_migration",
    "migrate", "validate_session_dict", "parse_session_text", "load_session", "save_session",
]

SCHEMA_ID = "session/1"

_NUM = {"type": "number"}
_VEC3 = {"type": "array", "items": _NUM, "minItems": 3, "maxItems": 3}

#: JSON schema of ``session/1``. ``design`` and ``wing`` are checked in depth by
#: ``geometry.ccm.CCMDesign.from_dict`` and ``geometry.wing.WingLayout.from_dict``.
SESSION_SCHEMA: dict = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "type": "object",
    "additionalProperties": False,
    "required": ["schema", "name", "design", "wing", "presets", "dsnm", "results", "ui"],
    "properties": {
        "schema": {"const": SCHEMA_ID},
        "name": {"type": "string", "maxLength": 200},
        "description": {"type": "string", "maxLength": 5000},
        "design": {"type": ["object", "null"]},
        "wing": {"type": ["object", "null"]},
        "presets": {
            "type": "object", "additionalProperties": False,
            "properties": {"design": {"type": ["string", "null"]}, "wing": {"type": ["string", "null"]}},
        },
        "dsnm": {
            "type": "object", "additionalProperties": False,
            "required": ["cycles"],
            "properties": {
                "cycles": {"type": "integer", "minimum": 1, "maximum": 200},
                "frame_rate_hz": {"type": "number", "exclusiveMinimum": 0, "maximum": 10000},
            },
        },
        "results": {
            "type": "object",
            "additionalProperties": {
                "type": "object", "additionalProperties": False,
                "required": ["kind", "file"],
                "properties": {
                    "kind": {"type": "string"},
                    "file": {"type": "string", "minLength": 1},
                    "summary": {"type": "object"},
                },
            },
        },
        "ui": {
            "type": "object", "additionalProperties": False,
            "properties": {
                "tab": {"enum": ["designer", "wing", "dsnm", "session", "study", "recordings"]},
                "camera": {
                    "type": ["object", "null"], "additionalProperties": False,
                    "required": ["position", "look_at", "up"],
                    "properties": {"position": _VEC3, "look_at": _VEC3, "up": _VEC3,
                                   "fov_rad": {"type": "number", "exclusiveMinimum": 0, "maximum": 3.2}},
                },
                "selected_cj": {"type": "integer", "minimum": 0},
                "playback_speed": {"type": "number", "exclusiveMinimum": 0, "maximum": 100},
                "loop": {"type": "boolean"},
                "show_axes": {"type": "boolean"},
                "study_selected": {"type": "integer", "minimum": 0},
                "cj_designs": {"type": "object", "additionalProperties": {"type": "object"}},
                "camera_preset": {"enum": ["3/4", "front", "top", "side", "follow tip"]},
                "color_by": {"enum": ["joint angle", "tip deviation"]},
            },
        },
    },
}

_VALIDATOR = jsonschema.Draft202012Validator(SESSION_SCHEMA)

# ----------------------------------------------------------------------------- migration

#: from-version -> function returning the dict upgraded to the *next* version
#: (each must set ``"schema"``). Chains are followed until ``SCHEMA_ID``.
MIGRATIONS: dict[str, Callable[[dict], dict]] = {}


def register_migration(from_version: str) -> Callable[[Callable[[dict], dict]], Callable[[dict], dict]]:
    """Decorator registering an upgrade from ``from_version`` to the next schema version."""
    def deco(fn: Callable[[dict], dict]) -> Callable[[dict], dict]:
        MIGRATIONS[from_version] = fn
        return fn
    return deco


def migrate(data: Any) -> dict:
    """Upgrade a parsed session document to ``SCHEMA_ID`` (returns a new dict).

    Raises ValueError naming the ``schema`` field when the version is missing,
    unknown or newer than this program understands.
    """
    if not isinstance(data, dict):
        raise ValueError(f"session file must hold a JSON object at the top level, not {type(data).__name__}")
    version = data.get("schema")
    if version is None:
        raise ValueError(f"session field 'schema' is missing; expected {SCHEMA_ID!r}")
    seen: set[str] = set()
    data = copy.deepcopy(data)
    while version != SCHEMA_ID:
        if not isinstance(version, str):
            raise ValueError(f"session field 'schema' = {version!r} is not a string; expected {SCHEMA_ID!r}")
        if version in seen or version not in MIGRATIONS:
            known = sorted([SCHEMA_ID, *MIGRATIONS])
            raise ValueError(f"session field 'schema' = {version!r} is not a version this program can read; "
                             f"readable versions: {known}")
        seen.add(version)
        data = MIGRATIONS[version](data)
        version = data.get("schema")
    return data


# ----------------------------------------------------------------------------- validation

def _field_name(path) -> str:
    parts = []
    for p in path:
        parts.append(f"[{p}]" if isinstance(p, int) else (("." if parts else "") + str(p)))
    return "".join(parts) or "(top level)"


def _check_finite_numbers(obj: Any, path: tuple = ()) -> None:
    if isinstance(obj, float) and not math.isfinite(obj):
        raise ValueError(f"session field '{_field_name(path)}' = {obj!r} is not finite")
    if isinstance(obj, dict):
        for k, v in obj.items():
            _check_finite_numbers(v, path + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            _check_finite_numbers(v, path + (i,))


def _deep_check(name: str, value: dict | None, module: str, cls: str) -> None:
    """Check ``value`` with ``module.cls.from_dict`` when that module exists in this build."""
    if value is None:
        return
    import importlib
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as e:
        if e.name != module:
            raise
        return
    try:
        getattr(mod, cls).from_dict(value)
    except (ValueError, TypeError, KeyError) as e:
        raise ValueError(f"session field '{name}' is not a valid {cls}: {e}") from None


def validate_session_dict(data: Any) -> dict:
    """Migrate and validate a parsed session document; return the current-version dict.

    Errors are ValueError naming the offending field (dotted path).
    """
    data = migrate(data)
    _check_finite_numbers(data)
    errors = sorted(_VALIDATOR.iter_errors(data), key=lambda e: (len(e.absolute_path), list(map(str, e.absolute_path))))
    if errors:
        e = errors[0]
        where = _field_name(e.absolute_path)
        if e.validator == "required":
            missing = [r for r in e.validator_value if isinstance(e.instance, dict) and r not in e.instance]
            raise ValueError(f"session field '{where}' is missing required field(s) {missing}")
        if e.validator == "additionalProperties":
            raise ValueError(f"session field '{where}': {e.message}")
        raise ValueError(f"session field '{where}' = {json.dumps(e.instance)[:80]} is invalid: {e.message}")
    _deep_check("design", data["design"], "geometry.ccm", "CCMDesign")
    _deep_check("wing", data["wing"], "geometry.wing", "WingLayout")
    return data


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not allowed in a session file (numbers must be finite)")


def parse_session_text(text: str, source: str = "<text>") -> dict:
    """Parse strict JSON (no NaN/Infinity); errors give the line and column."""
    try:
        return json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as e:
        raise ValueError(f"session file {source!r} is not valid JSON (truncated or damaged?): "
                         f"{e.msg} at line {e.lineno}, column {e.colno}") from None
    except ValueError as e:
        raise ValueError(f"session file {source!r}: {e}") from None


# ----------------------------------------------------------------------------- the value

def _default_ui() -> dict:
    return {"tab": "designer", "camera": None, "playback_speed": 1.0, "loop": True}


@dataclass(frozen=True)
class Session:
    """The serialisable workbench state (schema ``session/1``), JSON-ready values.

    design: ``CCMDesign``'s dict (SI units) or None.
    wing: ``WingLayout.to_dict()`` or None.
    presets: ``{"design": name|None, "wing": name|None}`` — the presets last chosen.
    dsnm: run settings, ``{"cycles": int}`` (+ optional ``frame_rate_hz``).
    results: key -> ``{"kind", "file" (relative to the sessions folder), "summary"}``.
    ui: camera (position/look_at/up in m, scene frame), tab, playback speed, loop.
    """

    name: str = "untitled"
    design: dict | None = None
    wing: dict | None = None
    presets: dict = field(default_factory=lambda: {"design": None, "wing": None})
    dsnm: dict = field(default_factory=lambda: {"cycles": 6})
    results: dict = field(default_factory=dict)
    ui: dict = field(default_factory=_default_ui)
    description: str = ""

    def to_dict(self) -> dict:
        d = {"schema": SCHEMA_ID, "name": self.name}
        if self.description:
            d["description"] = self.description
        d.update({"design": copy.deepcopy(self.design), "wing": copy.deepcopy(self.wing),
                  "presets": dict(self.presets), "dsnm": dict(self.dsnm),
                  "results": copy.deepcopy(self.results), "ui": copy.deepcopy(self.ui)})
        return d

    @classmethod
    def from_dict(cls, data: Any) -> "Session":
        """Migrate + validate (errors name the field) and build a Session."""
        d = validate_session_dict(data)
        return cls(name=d["name"], design=d["design"], wing=d["wing"],
                   presets={"design": None, "wing": None, **d["presets"]}, dsnm=d["dsnm"],
                   results=d["results"], ui=d["ui"], description=d.get("description", ""))

    def with_(self, **changes: Any) -> "Session":
        """A copy with fields replaced (validated)."""
        s = replace(self, **changes)
        validate_session_dict(s.to_dict())
        return s


#: every field of a Session: the ``changed`` set panels hear when a whole session is shown (a file opened)
SESSION_FIELDS = frozenset(f.name for f in fields(Session))


def load_session(path: str | os.PathLike) -> Session:
    """Read, migrate and validate a session file. The file is never modified."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise ValueError(f"session file {str(path)!r} does not exist") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ValueError(f"session file {str(path)!r} is not UTF-8 text ({e})") from None
    data = parse_session_text(text, str(path))
    try:
        return Session.from_dict(data)
    except ValueError as e:
        raise ValueError(f"session file {str(path)!r}: {e}") from None


def save_session(session: Session, path: str | os.PathLike) -> Path:
    """Validate and write atomically (a failed write leaves the old file intact)."""
    d = session.to_dict()
    validate_session_dict(d)
    return atomic_write_json(path, d)


# ----------------------------------------------------------------------------- the folder

#: schema families of the project's other JSON files, and where they are opened
_OTHER_KINDS = {"study": "a study file (open it in the Study tab)",
                "rig": "a rig description (choose it in the Recordings tab)"}


class SessionStore:
    """A sessions folder: open, save, save-as, autosave, result files by reference.

    Every name is confined to ``folder`` (``..``, absolute paths elsewhere and
    symlinks out are refused). ``current`` is the path last opened or saved.
    """

    RESULTS_DIR = "results"
    AUTOSAVE_DIR = ".autosave"

    def __init__(self, folder: str | os.PathLike) -> None:
        self.folder = Path(folder).resolve()
        self.folder.mkdir(parents=True, exist_ok=True)
        self.current: Path | None = None
        self.warnings: list[str] = []

    # paths ---------------------------------------------------------------
    def path(self, name: str | os.PathLike) -> Path:
        """The confined path of a session ``name`` (``.json`` added if missing)."""
        name = os.fspath(name)
        if not name or not name.strip():
            raise ValueError("session name is empty; give a file name such as 'my-wing.json'")
        p = confined_path(self.folder, name)
        if p.suffix.lower() != ".json":
            p = p.with_name(p.name + ".json")
        if p.parent.name == self.AUTOSAVE_DIR or p.parent.name == self.RESULTS_DIR:
            raise ValueError(f"session name {name!r} points into the reserved folder {p.parent.name!r}")
        return p

    def result_path(self, relative: str) -> Path:
        """Resolve a result reference (relative to the folder), confined."""
        return confined_path(self.folder, relative)

    #: JSON files larger than this are not read when listing (a session is a few kB)
    LIST_MAX_BYTES = 5_000_000

    def list(self) -> list[str]:
        """Session file names in the folder (sorted): only the JSON files that pass the session
        checks (strict JSON, migration, schema, design/wing classes); see :meth:`scan`."""
        return self.scan()[0]

    def scan(self) -> tuple[list[str], dict[str, str]]:
        """(session file names, {other JSON file: why it is not a session}) of the folder, sorted.

        Each ``*.json`` is read as JSON only (never executed) and checked as :func:`load_session`
        does; study (``study/1``) and rig (``rig/1``) files are named as such."""
        ok, other = [], {}
        for p in sorted(self.folder.glob("*.json")):
            if not p.is_file():
                continue
            try:
                if p.stat().st_size > self.LIST_MAX_BYTES:
                    raise ValueError(f"larger than {self.LIST_MAX_BYTES // 1_000_000} MB")
                data = parse_session_text(p.read_text(encoding="utf-8"), p.name)
                kind = data.get("schema") if isinstance(data, dict) else None
                if isinstance(kind, str) and kind.split("/")[0] in _OTHER_KINDS:
                    raise ValueError(_OTHER_KINDS[kind.split("/")[0]])
                validate_session_dict(data)
            except (ValueError, OSError, UnicodeDecodeError) as e:
                other[p.name] = str(e)
                continue
            ok.append(p.name)
        return ok, other

    # open / save ---------------------------------------------------------
    def open(self, name: str | os.PathLike) -> Session:
        """Open a session; result references whose files are missing are dropped with a warning."""
        p = self.path(name)
        s = load_session(p)
        self.warnings = []
        kept = {}
        for key, ref in s.results.items():
            try:
                rp = self.result_path(ref["file"])
            except ValueError as e:
                raise ValueError(f"session file {str(p)!r}: field 'results.{key}.file': {e}") from None
            if rp.is_file():
                kept[key] = ref
            else:
                self.warnings.append(f"result {key!r} refers to missing file {ref['file']!r}; dropped")
        if len(kept) != len(s.results):
            s = replace(s, results=kept)
        self.current = p
        return s

    def save(self, session: Session) -> Path:
        """Save to the current file (refused when there is none yet: use save_as)."""
        if self.current is None:
            raise ValueError("this session has no file yet; use 'save as' with a name")
        return self.save_as(session, self.current.name)

    def save_as(self, session: Session, name: str | os.PathLike) -> Path:
        """Save under a new name in the folder (result files stay shared by reference)."""
        p = self.path(name)
        save_session(session, p)
        self.current = p
        a = self._autosave_path(p)
        if a.exists():
            a.unlink()
        return p

    def _autosave_path(self, p: Path) -> Path:
        return self.folder / self.AUTOSAVE_DIR / p.name

    def autosave(self, session: Session) -> Path:
        """Write the autosave copy of the current session (never the user's file)."""
        name = self.current.name if self.current is not None else "untitled.json"
        p = self._autosave_path(self.folder / name)
        save_session(session, p)
        return p

    def autosave_for(self, name: str | os.PathLike) -> Path | None:
        """The autosave file of session ``name`` if it exists."""
        a = self._autosave_path(self.path(name))
        return a if a.is_file() else None

    def new_result_file(self, session_name: str, key: str, suffix: str = ".npz") -> tuple[Path, str]:
        """A fresh result path ``results/STEM-KEY[-n].suffix`` and its relative reference."""
        stem = Path(session_name).stem or "untitled"
        safe = "".join(c if (c.isalnum() or c in "-_") else "-" for c in f"{stem}-{key}")
        d = self.folder / self.RESULTS_DIR
        d.mkdir(parents=True, exist_ok=True)
        n = 0
        while True:
            rel = f"{self.RESULTS_DIR}/{safe}{'' if n == 0 else f'-{n}'}{suffix}"
            if not (self.folder / rel).exists():
                return self.result_path(rel), rel
            n += 1

"""What every bridge shares: optional imports of the project's parts and two small converters.

The bridges (``workbench.bridges.*``) are the app's only door to ``geometry`` and
``solvers`` (no viser here; importable headless). Everything physical is computed by
the owning packages; nothing here models physics.
"""
from __future__ import annotations

import importlib
from typing import Any

DEFAULT_DESIGN_PRESET = "fscm474a"
DEFAULT_WING_PRESET = "ga10-41"


def _module(name: str):
    """Import ``name`` or return None when that part of the project is not in this build."""
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as e:
        if e.name is not None and name.startswith(e.name):
            return None
        raise


def ccm_module():
    return _module("geometry.ccm")


def wing_module():
    return _module("geometry.wing")


def dsnm_module():
    return _module("solvers.dsnm")


def _as_dict(obj: Any) -> dict:
    if isinstance(obj, dict):
        return obj
    if hasattr(obj, "to_dict"):
        return obj.to_dict()
    from dataclasses import asdict
    return asdict(obj)


def json_copy(obj: Any) -> Any:
    import json
    return json.loads(json.dumps(obj))

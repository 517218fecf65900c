"""Family record, registry and the worker entry point ``evaluate_design`` (no family here)."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

__all__ = ["Family", "FAMILIES", "get_family", "evaluate_design", "register_family"]

Evaluate = Callable[[Mapping[str, float], Mapping[str, Any]], dict[str, float]]
Constraint = Callable[[Mapping[str, float], Mapping[str, Any]], float]


@dataclass(frozen=True)
class Family:
    """A named problem family: ``evaluate(inputs, params) -> outputs`` (pure, picklable by name).

    ``constraints`` maps a name to a cheap g(inputs, params) ≤ 0 evaluated before the
    expensive model (nonlinear constraints of the study file). ``variables`` lists the
    allowed input names (None: any). ``standin`` marks a cheap stand-in for a real model.
    """

    name: str
    evaluate: Evaluate
    outputs: tuple[str, ...]
    variables: tuple[str, ...] | None = None
    constraints: dict[str, Constraint] = field(default_factory=dict)
    standin: bool = False
    description: str = ""
    #: model version (a string, or a callable giving it) that evaluation caches key on
    version: str | Callable[[], str] = "1"

    def model_version(self) -> str:
        return self.version() if callable(self.version) else str(self.version)


FAMILIES: dict[str, Family] = {}


def register_family(family: Family) -> Family:
    FAMILIES[family.name] = family
    return family


def get_family(name: str) -> Family:
    if name not in FAMILIES:
        raise ValueError(f"family = {name!r} is not known; choose one of {sorted(FAMILIES)}")
    return FAMILIES[name]


def evaluate_design(family: str, params: Mapping[str, Any], inputs: Mapping[str, float]) -> dict[str, Any]:
    """Evaluate one design; never raises for a model failure.

    Returns ``{"status": "ok"|"failed", "outputs": dict|None, "error": str|None,
    "time_s": float}``. Module-level so process pools and Dask workers can call it.
    """
    t0 = time.perf_counter()
    try:
        fam = get_family(family)
        out = fam.evaluate(inputs, params)
        clean = {}
        for k, v in out.items():
            v = float(v)
            if not math.isfinite(v):
                raise ArithmeticError(f"output {k} = {v} is not finite")
            clean[k] = v
        return {"status": "ok", "outputs": clean, "error": None, "time_s": time.perf_counter() - t0}
    except Exception as e:  # a failed evaluation is recorded, never fatal
        return {"status": "failed", "outputs": None, "error": f"{type(e).__name__}: {e}",
                "time_s": time.perf_counter() - t0}

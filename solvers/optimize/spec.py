"""The study file (JSON, schema "study/1"): everything a study is, declared, not coded.

```
{"schema": "study/1", "name": str, "family": str, "family_params": {...},
 "variables": [{"name": str, "lower": num, "upper": num}, ...],
 "objectives": [{"output": str, "scaling": num, "duality": 1|-1,
                 "cutoff": num|null (∞), "weight": num}, ...],
 "penalties": [{"output": str, "scaling": num, "cutoff": num}, ...],
 "constraints": {"linear": [{"coefficients": {var: num}, "upper": num}, ...],
                 "nonlinear": [name, ...]},          # family constraint g(x) ≤ 0
 "budget": {"population": int, "generations": int, "max_evaluations": int|null},
 "convergence": {"stall_generations": int, "spread_tolerance": num} | null,
 "duplicate_tolerance": num,     # per variable, as a fraction of (upper − lower)
 "seed": int,
 "operators": {"crossover_eta": num, "crossover_prob": num, "mutation_eta": num},
 "surrogate": null | {"model": "gp"|"forest", "candidates": int, "evaluations_per_generation": int,
               "exploration": num (β of the σ bonus, 1), "local_fraction": num (0.3)},
 "archive": "file name in the study file's folder",
 "cache": "file name in the study file's folder" | null,   # evaluation cache shared by studies
 "confirm": null | {"family_params": {...}, "budget": int|null}}   # multi-fidelity: see below
```
With ``confirm``, every evaluation of the search is a screening run (``family_params``,
e.g. the coarse mesh; archived ``screened``); when the search stops, each design of the
screened APOF is run again with ``family_params`` updated by ``confirm.family_params``
(e.g. the default mesh) and archived ``ok``: the reported APOF holds confirmed
designs only. ``confirm.budget`` (null: all) caps how many designs of the screened APOF
are confirmed; they are taken in order of decreasing crowding distance on the screened
front (its extremes first, ties by archive id), and the study result says how many
screened-front designs stay unconfirmed (never shown as Pareto-optimal).
```
```
Units are those of the variable and output names (deg, mm, N·m/rad, %), i.e. the
edges; families convert to SI.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import jsonschema

from geometry.validate import check_finite
from solvers.io import confined_path, read_json

from .families import get_family
from .objectives import ObjectiveSpec, PenaltySpec

__all__ = ["Variable", "LinearConstraint", "StudySpec", "STUDY_SCHEMA", "load_study", "parse_study"]

_NUM = {"type": "number"}
STUDY_SCHEMA: dict = {
    "type": "object",
    "required": ["schema", "family", "variables", "objectives", "budget", "seed"],
    "additionalProperties": False,
    "properties": {
        "schema": {"const": "study/1"},
        "name": {"type": "string"},
        "description": {"type": "string"},
        "family": {"type": "string"},
        "family_params": {"type": "object"},
        "variables": {"type": "array", "minItems": 1, "items": {
            "type": "object", "required": ["name", "lower", "upper"], "additionalProperties": False,
            "properties": {"name": {"type": "string", "minLength": 1}, "lower": _NUM, "upper": _NUM}}},
        "objectives": {"type": "array", "minItems": 1, "items": {
            "type": "object", "required": ["output"], "additionalProperties": False,
            "properties": {"output": {"type": "string"}, "scaling": _NUM, "duality": {"enum": [1, -1]},
                           "cutoff": {"type": ["number", "null"]}, "weight": _NUM}}},
        "penalties": {"type": "array", "items": {
            "type": "object", "required": ["output", "cutoff"], "additionalProperties": False,
            "properties": {"output": {"type": "string"}, "scaling": _NUM, "cutoff": _NUM}}},
        "constraints": {"type": "object", "additionalProperties": False, "properties": {
            "linear": {"type": "array", "items": {
                "type": "object", "required": ["coefficients", "upper"], "additionalProperties": False,
                "properties": {"coefficients": {"type": "object", "additionalProperties": _NUM},
                               "upper": _NUM}}},
            "nonlinear": {"type": "array", "items": {"type": "string"}}}},
        "budget": {"type": "object", "required": ["population", "generations"], "additionalProperties": False,
                   "properties": {"population": {"type": "integer", "minimum": 4},
                                  "generations": {"type": "integer", "minimum": 0},
                                  "max_evaluations": {"type": ["integer", "null"], "minimum": 1}}},
        "convergence": {"type": ["object", "null"], "additionalProperties": False, "properties": {
            "stall_generations": {"type": "integer", "minimum": 2},
            "spread_tolerance": {"type": "number", "exclusiveMinimum": 0}}},
        "duplicate_tolerance": {"type": "number", "minimum": 0},
        "seed": {"type": "integer", "minimum": 0},
        "operators": {"type": "object", "additionalProperties": False, "properties": {
            "crossover_eta": _NUM, "crossover_prob": _NUM, "mutation_eta": _NUM}},
        "surrogate": {"type": ["object", "null"], "additionalProperties": False, "properties": {
            "model": {"enum": ["gp", "forest"]},
            "candidates": {"type": "integer", "minimum": 2},
            "evaluations_per_generation": {"type": "integer", "minimum": 1},
            "exploration": {"type": "number", "minimum": 0},
            "local_fraction": {"type": "number", "minimum": 0, "maximum": 1}}},
        "archive": {"type": "string", "minLength": 1},
        "cache": {"type": ["string", "null"], "minLength": 1},
        "confirm": {"type": ["object", "null"], "additionalProperties": False, "required": ["family_params"],
                    "properties": {"family_params": {"type": "object"},
                                   "budget": {"type": ["integer", "null"], "minimum": 0}}},
    },
}


@dataclass(frozen=True)
class Variable:
    """A design variable in the unit its name states, bounded lower ≤ x ≤ upper."""

    name: str
    lower: float
    upper: float

    def __post_init__(self) -> None:
        check_finite(f"variable {self.name}: lower", self.lower)
        check_finite(f"variable {self.name}: upper", self.upper)
        if not self.lower < self.upper:
            raise ValueError(f"variable {self.name}: lower = {self.lower:g} must be < upper = {self.upper:g}")


@dataclass(frozen=True)
class LinearConstraint:
    """Σ coefficients[var]·var ≤ upper (eq. 2.5, 4.2, 5.3)."""

    coefficients: tuple[tuple[str, float], ...]
    upper: float


@dataclass(frozen=True)
class StudySpec:
    """A parsed, validated study file (see module docstring)."""

    family: str
    variables: tuple[Variable, ...]
    objectives: tuple[ObjectiveSpec, ...]
    population: int
    generations: int
    seed: int
    name: str = "study"
    family_params: Mapping[str, Any] = field(default_factory=dict)
    penalties: tuple[PenaltySpec, ...] = ()
    linear: tuple[LinearConstraint, ...] = ()
    nonlinear: tuple[str, ...] = ()
    max_evaluations: int | None = None
    stall_generations: int = 5
    spread_tolerance: float | None = 1e-3
    duplicate_tolerance: float = 1e-9
    crossover_eta: float = 15.0
    crossover_prob: float = 0.9
    mutation_eta: float = 20.0
    surrogate: Mapping[str, Any] | None = None
    archive: str = "study.archive.jsonl"
    cache: str | None = None
    confirm: Mapping[str, Any] | None = None
    raw: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @property
    def names(self) -> list[str]:
        return [v.name for v in self.variables]


def parse_study(doc: Any, where: str = "study") -> StudySpec:
    """Validate a study document against STUDY_SCHEMA and the family; ValueError names the field."""
    try:
        jsonschema.validate(doc, STUDY_SCHEMA)
    except jsonschema.ValidationError as e:
        loc = "/".join(str(p) for p in e.absolute_path) or "(top level)"
        raise ValueError(f"{where}: field {loc}: {e.message}") from None
    fam = get_family(doc["family"])
    variables = tuple(Variable(v["name"], v["lower"], v["upper"]) for v in doc["variables"])
    names = [v.name for v in variables]
    if len(set(names)) != len(names):
        raise ValueError(f"{where}: variables: names {names} repeat")
    if fam.variables is not None and set(names) != set(fam.variables):
        raise ValueError(f"{where}: variables {names} do not match family {fam.name!r}, which needs {list(fam.variables)}")
    if fam.name == "zdt1" and (any(not n.startswith("x") or not n[1:].isdigit() for n in names)):
        raise ValueError(f"{where}: variables {names}: zdt1 needs x1..xn")
    objs = []
    for o in doc["objectives"]:
        cut = o.get("cutoff")
        objs.append(ObjectiveSpec(o["output"], float(o.get("scaling", 1.0)), int(o.get("duality", 1)),
                                  math.inf if cut is None else float(cut), float(o.get("weight", 0.0))))
    pens = tuple(PenaltySpec(p["output"], float(p["cutoff"]), float(p.get("scaling", 1.0)))
                 for p in doc.get("penalties", []))
    for o in [*objs, *pens]:
        if o.output not in fam.outputs:
            raise ValueError(f"{where}: output {o.output!r} is not produced by family {fam.name!r}; "
                             f"choose one of {list(fam.outputs)}")
    cons = doc.get("constraints", {}) or {}
    lin = []
    for i, c in enumerate(cons.get("linear", [])):
        bad = [k for k in c["coefficients"] if k not in names]
        if bad:
            raise ValueError(f"{where}: constraints/linear/{i}: variables {bad} are not study variables {names}")
        lin.append(LinearConstraint(tuple((k, float(v)) for k, v in c["coefficients"].items()), float(c["upper"])))
    nl = tuple(cons.get("nonlinear", []))
    for n in nl:
        if n not in fam.constraints:
            raise ValueError(f"{where}: constraints/nonlinear: {n!r} is not a constraint of family "
                             f"{fam.name!r}; choose from {sorted(fam.constraints)}")
    budget = doc["budget"]
    conv = doc.get("convergence", {})
    ops = doc.get("operators", {})
    sur = doc.get("surrogate")
    if sur is not None:
        sur = {"model": sur.get("model", "gp"), "candidates": int(sur.get("candidates", 20 * budget["population"])),
               "evaluations_per_generation": int(sur.get("evaluations_per_generation", max(2, budget["population"] // 5))),
               "exploration": float(sur.get("exploration", 1.0)), "local_fraction": float(sur.get("local_fraction", 0.3))}
    archive = doc.get("archive", f"{doc.get('name', 'study')}.archive.jsonl")
    return StudySpec(
        family=fam.name, variables=variables, objectives=tuple(objs), population=int(budget["population"]),
        generations=int(budget["generations"]), seed=int(doc["seed"]), name=str(doc.get("name", "study")),
        family_params=dict(doc.get("family_params", {})), penalties=pens, linear=tuple(lin), nonlinear=nl,
        max_evaluations=budget.get("max_evaluations"),
        stall_generations=int((conv or {}).get("stall_generations", 5)),
        spread_tolerance=None if conv is None else float(conv.get("spread_tolerance", 1e-3)),
        duplicate_tolerance=float(doc.get("duplicate_tolerance", 1e-9)),
        crossover_eta=float(ops.get("crossover_eta", 15.0)), crossover_prob=float(ops.get("crossover_prob", 0.9)),
        mutation_eta=float(ops.get("mutation_eta", 20.0)), surrogate=sur, archive=archive,
        cache=doc.get("cache"), confirm=doc.get("confirm"), raw=doc)


def load_study(path: str | Path) -> tuple[StudySpec, Path]:
    """Read and validate a study file; returns (spec, archive path confined to its folder)."""
    path = Path(path)
    spec = parse_study(read_json(path), where=str(path))
    return spec, confined_path(path.parent, spec.archive)

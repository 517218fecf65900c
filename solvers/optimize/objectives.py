"""Objective form of the dissertation's studies: F_n = f_n·κ_n·Λ_n + w_n·Ω.

Eq. 2.6–2.9 (BTSCM, Table 2.2), eq. 4.4 (DSNM, Table 4.1), eq. 5.4–5.8 (FSCM,
Table 5.2). ``f_n`` is a model output (any unit; the study file names it),
``κ_n`` its scaling, ``Λ_n`` the duality (+1 minimise, −1 maximise), and the
penalty Ω = Σ_n λ_n (f_n·κ_n / g_n − 1) with λ_n = 1 where f_n·κ_n exceeds its
cutoff g_n (g_n = ∞: never penalised). ``w_n`` is the weight with which the
penalty enters objective n. Penalty terms may also come from outputs that are
not objectives (``extra`` penalties of the study file).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from geometry.validate import check_choice, check_finite, check_positive

__all__ = ["ObjectiveSpec", "PenaltySpec", "penalty", "compose"]


@dataclass(frozen=True)
class ObjectiveSpec:
    """One objective F_n. ``output`` names the model output f_n; ``scaling`` κ_n
    (1/unit of f_n); ``duality`` Λ_n ∈ {+1, −1}; ``cutoff`` g_n on f_n·κ_n
    (``math.inf`` = none); ``weight`` w_n of the penalty Ω in F_n."""

    output: str
    scaling: float = 1.0
    duality: int = 1
    cutoff: float = math.inf
    weight: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.output, str) or not self.output:
            raise ValueError(f"objective output = {self.output!r} must be a non-empty output name")
        check_finite(f"objective {self.output}: scaling", self.scaling)
        if self.scaling == 0:
            raise ValueError(f"objective {self.output}: scaling = 0 is not allowed; use a non-zero factor")
        check_choice(f"objective {self.output}: duality", self.duality, (1, -1))
        if not (isinstance(self.cutoff, (int, float)) and (self.cutoff == math.inf or math.isfinite(self.cutoff))):
            raise ValueError(f"objective {self.output}: cutoff = {self.cutoff!r} must be a finite number or null (∞)")
        if self.cutoff != math.inf:
            check_positive(f"objective {self.output}: cutoff", self.cutoff)
        check_positive(f"objective {self.output}: weight", self.weight, allow_zero=True)


@dataclass(frozen=True)
class PenaltySpec:
    """A penalty-only term: λ(f·κ/g − 1) added to Ω, for an output that is not an objective."""

    output: str
    cutoff: float
    scaling: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.output, str) or not self.output:
            raise ValueError(f"penalty output = {self.output!r} must be a non-empty output name")
        check_positive(f"penalty {self.output}: cutoff", self.cutoff)
        check_finite(f"penalty {self.output}: scaling", self.scaling)


def _term(value: float, scaling: float, cutoff: float) -> float:
    """λ (f κ / g − 1), λ = 1 only where f κ / g − 1 > 0 (eq. 2.8–2.9, 5.7–5.8)."""
    if cutoff == math.inf:
        return 0.0
    v = value * scaling / cutoff - 1.0
    return v if v > 0.0 else 0.0


def penalty(outputs: Mapping[str, float], objectives: Sequence[ObjectiveSpec],
            extra: Sequence[PenaltySpec] = ()) -> float:
    """Ω = Σ λ_n (f_n κ_n / g_n − 1) over objectives and extra penalty terms (dimensionless)."""
    total = 0.0
    for o in objectives:
        total += _term(float(outputs[o.output]), o.scaling, o.cutoff)
    for p in extra:
        total += _term(float(outputs[p.output]), p.scaling, p.cutoff)
    return total


def compose(outputs: Mapping[str, float], objectives: Sequence[ObjectiveSpec],
            extra: Sequence[PenaltySpec] = ()) -> tuple[np.ndarray, float]:
    """Return (F, Ω): F_n = f_n κ_n Λ_n + w_n Ω for every objective (all minimised)."""
    missing = [o.output for o in objectives if o.output not in outputs] + \
              [p.output for p in extra if p.output not in outputs]
    if missing:
        raise ValueError(f"model outputs {missing} are missing; the model gave {sorted(outputs)}")
    om = penalty(outputs, objectives, extra)
    F = np.array([float(outputs[o.output]) * o.scaling * o.duality + o.weight * om for o in objectives])
    return F, om

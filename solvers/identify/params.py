"""The one parameter type of identification: a bounded, named model parameter (SI units).

:class:`Parameter` extends the optimiser's :class:`solvers.optimize.spec.Variable`
(name, lower ≤ x ≤ upper) by what calibration and diagnosis need: a nominal value
(the rig's value of a re-tuned parameter; for an effect's parameter its "absent"
value, at which the effect changes nothing, so models nest), a typical size
``probe`` (screening step and optimiser scale), log search (stiffness and damping
spanning decades) and how a note prints it (label, unit, report scale/unit).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from solvers.optimize.spec import Variable

__all__ = ["Parameter"]


@dataclass(frozen=True)
class Parameter(Variable):
    """A tunable parameter (module docstring). ``nominal``: start / rig value, or the no-effect value
    of an effect parameter (:attr:`absent`); ``probe``: a typical size (``nominal + probe`` within the
    bounds); ``log``: search log(value) uniformly (lower > 0); ``nominal_in_bounds=False`` lets the
    no-effect value sit just outside the bounds when an effect cannot be simulated continuously down
    to "off" (a clamp compliance → 0 is an infinitely stiff spring); ``tolerance``: the smallest
    departure from the no-effect value of interest (0: none declared; see
    :class:`solvers.identify.select.SmallestEffect`)."""

    nominal: float = 0.0
    log: bool = False
    probe: float = 0.0
    label: str = ""
    unit: str = ""
    report_scale: float = 1.0
    report_unit: str = ""
    nominal_in_bounds: bool = True
    #: a declared tolerance [SI, same unit]: a departure from the no-effect value this small is not of
    #: interest (the rig is not built closer; e.g. camera alignment 0.05°); 0 = none declared
    tolerance: float = 0.0

    def __post_init__(self) -> None:
        lo, hi = self.lower, self.upper
        if not (isinstance(lo, (int, float)) and isinstance(hi, (int, float)) and math.isfinite(lo)
                and math.isfinite(hi) and lo < hi):
            raise ValueError(f"parameter {self.name!r}: lower bound {lo!r} must be below upper bound {hi!r} "
                             "(bounds finite, lower < upper)")
        if not math.isfinite(self.nominal):
            raise ValueError(f"parameter {self.name!r}: nominal {self.nominal!r} must be finite")
        if self.nominal_in_bounds and not lo <= self.nominal <= hi:
            raise ValueError(f"parameter {self.name!r}: nominal = {self.nominal:g} lies outside [{lo:g}, {hi:g}]")
        if not (math.isfinite(self.tolerance) and self.tolerance >= 0):
            raise ValueError(f"parameter {self.name!r}: tolerance = {self.tolerance!r} must be finite and ≥ 0")
        if self.log and lo <= 0:
            raise ValueError(f"parameter {self.name!r}: log search needs lower bound > 0, got {lo:g}")
        if not self.label:
            object.__setattr__(self, "label", self.name)

    @property
    def absent(self) -> float:
        """The value at which an effect's parameter changes nothing (= nominal)."""
        return self.nominal

    @property
    def scale(self) -> float:
        """Typical size for scaling optimiser variables: the probe, else a tenth of the range."""
        return abs(self.probe) if self.probe else 0.1 * (self.upper - self.lower)

    def to_unit(self, v: float) -> float:
        if self.log:
            return (math.log(v) - math.log(self.lower)) / (math.log(self.upper) - math.log(self.lower))
        return (v - self.lower) / (self.upper - self.lower)

    def from_unit(self, u: float) -> float:
        u = min(1.0, max(0.0, float(u)))
        if self.log:
            return math.exp(math.log(self.lower) + u * (math.log(self.upper) - math.log(self.lower)))
        return self.lower + u * (self.upper - self.lower)

    def at_bound(self, v: float, rel: float = 1e-3) -> str | None:
        """'lower' / 'upper' when ``v`` sits within ``rel`` of the range at a bound, else None."""
        span = self.upper - self.lower
        if v <= self.lower + rel * span:
            return "lower"
        if v >= self.upper - rel * span:
            return "upper"
        return None

    def fmt(self, value: float, half_width: float | None = None) -> str:
        u = self.report_unit or self.unit
        u = f" {u}" if u and u != "%" else u
        v = value * self.report_scale
        if half_width is None or not math.isfinite(half_width):
            return f"{self.label} = {v:.3g}{u}"
        return f"{self.label} = {v:.3g} ± {abs(half_width * self.report_scale):.2g}{u} (95 %)"

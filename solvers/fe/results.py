"""Values of the CCM FE (SPEC §4): load cases in, results out; no solver here.

:class:`LoadCase` / :func:`standard_cases` (App. A.2 loads), :class:`StepStatus`,
:class:`CaseResult`, :class:`CCMResponse`, and :func:`mass_properties` (eq. 2.3,
∫ρ dV with the inertia about the centroid). Both engines (``solvers.fe.solver``
and ``solvers.fe.calculix``) build their answers from these, so neither imports
the other.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from geometry.validate import check_finite, check_positive, check_range

from .elements import QP, geometry_at_qp, shape

__all__ = ["LoadCase", "StepStatus", "CaseResult", "CCMResponse", "MassProperties", "standard_cases",
           "cj_cases", "CJ_BENDING_NM", "CJ_STOP_VON_MISES_PA", "YIELD_CAP_FACTOR", "mass_properties"]


@dataclass(frozen=True)
class LoadCase:
    """A moment history on the tip reference point (N·m, CCM frame x, y, z).

    ``preload_nm`` is applied first in ``preload_steps`` increments and held
    constant; ``moment_nm`` is then ramped from 0 in ``n_steps`` increments.
    ``curve_axis`` (0, 1, 2) says which ramped component the curve reports.
    ``stop_von_mises_pa``: when set, the ramp stops before the first converged increment whose
    peak von Mises stress would exceed it (that state is discarded; §3.6.2: "an increasing
    applied moment from zero until the yield stress of the material was reached");
    ``moment_nm`` is then only the ramp's cap.
    """

    name: str
    moment_nm: tuple[float, float, float]
    preload_nm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    n_steps: int = 10
    preload_steps: int = 2
    stop_von_mises_pa: float | None = None

    def __post_init__(self) -> None:
        m = tuple(check_finite(f"moment_nm[{i}]", v) for i, v in enumerate(self.moment_nm))
        p = tuple(check_finite(f"preload_nm[{i}]", v) for i, v in enumerate(self.preload_nm))
        if len(m) != 3 or len(p) != 3:
            raise ValueError("moment_nm and preload_nm must have 3 components (Mx, My, Mz) N·m")
        if not any(m):
            raise ValueError(f"load case {self.name!r}: moment_nm is zero; a ramped moment is required")
        check_range("n_steps", self.n_steps, 1, 1000)
        check_range("preload_steps", self.preload_steps, 1, 100)
        if self.stop_von_mises_pa is not None:
            object.__setattr__(self, "stop_von_mises_pa", check_positive("stop_von_mises_pa", self.stop_von_mises_pa, "Pa"))
        object.__setattr__(self, "moment_nm", m)
        object.__setattr__(self, "preload_nm", p)

    @property
    def curve_axis(self) -> int:
        return int(np.argmax(np.abs(self.moment_nm)))


def standard_cases(bending_nm: float = 0.635, sweep_nm: float = 0.1, n_steps: int = 10,
                   which: str = "both") -> list[LoadCase]:
    """SPEC §4 / App. A.2 cases: upstroke +Mx and downstroke −Mx, each with constant +Mz.

    which: "upstroke", "downstroke", "both", or "all" (both plus independent
    moments about each axis: bend_pos, bend_neg, twist (+My), sweep (+Mz)).
    """
    check_positive("bending_nm", bending_nm, "N·m")
    check_positive("sweep_nm", sweep_nm, "N·m", allow_zero=True)
    up = LoadCase("upstroke", (bending_nm, 0, 0), (0, 0, sweep_nm), n_steps)
    down = LoadCase("downstroke", (-bending_nm, 0, 0), (0, 0, sweep_nm), n_steps)
    if which == "upstroke":
        return [up]
    if which == "downstroke":
        return [down]
    if which == "both":
        return [up, down]
    if which == "all":
        return [up, down,
                LoadCase("bend_pos", (bending_nm, 0, 0), n_steps=n_steps),
                LoadCase("bend_neg", (-bending_nm, 0, 0), n_steps=n_steps),
                LoadCase("twist", (0, bending_nm, 0), n_steps=n_steps),
                LoadCase("sweep", (0, 0, bending_nm), n_steps=n_steps)]
    raise ValueError(f"which = {which!r} is not allowed; choose one of ['all', 'both', 'downstroke', 'upstroke']")


#: the App. A.2 working bending moment (N·m); the CJ ramps run to YIELD_CAP_FACTOR times it
CJ_BENDING_NM = 0.635
#: the CJ ramps' cap as a multiple of their moment: they stop at the yield stress first (§3.6.2)
YIELD_CAP_FACTOR = 3.0
#: App. C yield stress of Delrin (Pa): where the CJ ramps stop (§3.6.2)
CJ_STOP_VON_MISES_PA = 45e6


def cj_cases(bending_nm: float = CJ_BENDING_NM, twist_nm: float | None = None, sweep_nm: float | None = None,
             n_steps: int = 10, stop_von_mises_pa: float | None = CJ_STOP_VON_MISES_PA) -> list[LoadCase]:
    """The load cases a CJ is extracted from (§5.6.1: "independent loading conditions, i.e.
    kφφ is the stiffness when a moment is applied in bending with no moments in twist or
    sweep"): bend_pos (+Mx), bend_neg (−Mx), twist_pos / twist_neg (±My), sweep_pos /
    sweep_neg (±Mz), each from zero. Both signs of twist and sweep because an FSCM's gap
    also closes in sweep (§5.6.1: "an asymmetry in sweep of 115 %"), so their symmetric
    stiffness is the pre-contact slope, as for bending. twist_nm and sweep_nm default to
    bending_nm.

    With ``stop_von_mises_pa`` (default the 45 MPa yield of App. C) every ramp runs "from zero
    until the yield stress of the material was reached ... for positive moments and negative
    moments separately" (§3.6.2, the only place the text says how a CJ's stiffness was taken
    from the FE): the moments are then caps of YIELD_CAP_FACTOR × the given values, reached in
    YIELD_CAP_FACTOR × n_steps increments (bending) and half as many (twist, sweep; ≥ 2), so an
    increment is the same size as without the stop. None: ramps to the given moments
    (App. A.2's 0.635 N·m) in n_steps increments."""
    check_positive("bending_nm", bending_nm, "N·m")
    tw = bending_nm if twist_nm is None else check_positive("twist_nm", twist_nm, "N·m")
    sw = bending_nm if sweep_nm is None else check_positive("sweep_nm", sweep_nm, "N·m")
    f = 1.0 if stop_von_mises_pa is None else YIELD_CAP_FACTOR
    n1 = max(1, int(round(f * int(n_steps))))
    n2 = max(2, n1 // 2)
    b, tw, sw = f * bending_nm, f * tw, f * sw
    kw = {"stop_von_mises_pa": stop_von_mises_pa}
    return [LoadCase("bend_pos", (b, 0, 0), n_steps=n1, **kw), LoadCase("bend_neg", (-b, 0, 0), n_steps=n1, **kw),
            LoadCase("twist_pos", (0, tw, 0), n_steps=n2, **kw), LoadCase("twist_neg", (0, -tw, 0), n_steps=n2, **kw),
            LoadCase("sweep_pos", (0, 0, sw), n_steps=n2, **kw), LoadCase("sweep_neg", (0, 0, -sw), n_steps=n2, **kw)]


@dataclass(frozen=True)
class StepStatus:
    """One load increment: load fraction reached, Newton iterations, converged flag, note."""

    load_fraction: float
    iterations: int
    converged: bool
    residual: float
    contact_nodes: int
    note: str = ""


@dataclass(frozen=True)
class CaseResult:
    """Result of one load case (SI units; angles rad).

    moments_nm (n,3): applied tip moment at each converged state (row 0 = unloaded);
    rotations_rad (n,3): tip rotation vector (φ, θ, ψ) at those states;
    curve: (n,4) [ramped moment component, φ, θ, ψ] over the ramp (rad);
    tip_rad: final (φ, θ, ψ); peak_von_mises_pa: max Cauchy von Mises at the
    quadrature points of the final state; element_von_mises_pa (ne,) element
    maxima and nodal_von_mises_pa (n,) nodal averages for display;
    displacement_m (n,3) final; converged: every step converged; status text;
    curve_von_mises_pa (n,) peak von Mises at each curve row (row 0 = ramp start), or None
    when the engine did not record it; stopped_at_limit: the ramp stopped at the case's
    ``stop_von_mises_pa`` (every reported state is at or below it).
    """

    name: str
    moments_nm: np.ndarray
    rotations_rad: np.ndarray
    curve: np.ndarray
    tip_rad: np.ndarray
    peak_von_mises_pa: float
    element_von_mises_pa: np.ndarray
    nodal_von_mises_pa: np.ndarray
    displacement_m: np.ndarray
    converged: bool
    status: str
    steps: tuple[StepStatus, ...]
    contact_nodes: int
    curve_von_mises_pa: np.ndarray | None = None
    stopped_at_limit: bool = False


@dataclass(frozen=True)
class CCMResponse:
    """FE response of a CCM: cases by name, mass (kg), volume (m³), inertia about the
    centroid (kg·m², CCM axes), centroid_m, dofs, seconds, backend, the mesh's points and tets."""

    cases: dict
    mass_kg: float
    volume_m3: float
    centroid_m: np.ndarray
    inertia_kg_m2: np.ndarray
    dofs: int
    seconds: float
    backend: str
    points_m: np.ndarray
    tets: np.ndarray

    def to_json(self) -> dict:
        """The SPEC §9 `workbench fe` object (degrees, grams at this edge)."""
        out = {}
        for name, c in self.cases.items():
            out[name] = {
                "tip_deg": dict(zip(("phi", "theta", "psi"), np.degrees(c.tip_rad).tolist())),
                "peak_von_mises_pa": c.peak_von_mises_pa,
                "converged": c.converged,
                "status": c.status,
                "curve": [[r[0], *np.degrees(r[1:]).tolist()] for r in c.curve.tolist()],
            }
        return {"cases": out, "mass_g": 1000 * self.mass_kg, "dofs": self.dofs,
                "seconds": self.seconds, "backend": self.backend}


@dataclass(frozen=True)
class MassProperties:
    """Mass (kg), volume (m³), centroid (m) and inertia about the centroid (kg·m², mesh axes)."""

    mass_kg: float
    volume_m3: float
    centroid_m: np.ndarray
    inertia_kg_m2: np.ndarray


def mass_properties(points_m: np.ndarray, tets: np.ndarray, rho_kg_m3: float) -> MassProperties:
    """Eq. 2.3 m = ∫ρ dV over a P2 tet mesh (4-point rule, exact for straight-sided
    tets), with the centroid and the inertia tensor ρ∫(|r|²I − r rᵀ) dV about it."""
    X = np.asarray(points_m, float)
    T = np.asarray(tets)
    _, wdet, _ = geometry_at_qp(X, T)
    N = shape(QP)
    xq = np.einsum("qa,eai->eqi", N, X[T])
    V = float(wdet.sum())
    c = (xq * wdet[..., None]).sum(axis=(0, 1)) / V
    d = xq - c
    r2 = (d ** 2).sum(-1)
    J = rho_kg_m3 * np.einsum("eq,eqij->ij", wdet, r2[..., None, None] * np.eye(3) - d[..., :, None] * d[..., None, :])
    return MassProperties(float(rho_kg_m3 * V), V, c, J)

"""The unnamed term: a regularised generalised torque where the localisation points (issue 16 deliverable 5).

When neither a named nor a structural candidate explains a significant residual, the model is given
a generalised torque at one spring joint about one axis, a smooth function of the local state::

    Tq(q, q̇) = f(q) + cv·q̇ + cq·|q̇|·q̇        [N·m; resistive sign, like the joint's spring]

f piecewise linear through ``n_knots`` values spread over the angle range the base model's joint
sweeps (10 % beyond it), cv and cq a viscous and a quadratic rate part (``solvers.dsnm.terms``
``JointLawTerm.piecewise_linear`` + ``JointLawTerm.damping``, compiled). Regularisation: the
second differences of the knot values (a roughness penalty, one whitened row each, scale ``smooth``
× the probe torque) enter the fit as prior rows, so a wiggle must pay in χ². It is accepted on the
same evidence as any effect (training BIC and held-out χ²) and reported as what it is — the model
now carries physics it was not told about — with its shape in words and as plot data.

Place: the outermost spring joint inboard of the innermost marker the localisation names (the CCM
hinge when those markers are outboard of it; else a 3R spar joint or the mount). Axis: a z or y
residual → flapping (φ), an x residual → sweep (ψ).
"""
from __future__ import annotations

from typing import Mapping

import numpy as np

from ..model import DSNMSetup, JointLawTerm, setup_for
from ..params import Parameter
from .base import Effect
from .structural import AXIS_WORDS, joint_words

__all__ = ["nonparametric_candidate"]

_AXIS_OF = {"z": 0, "y": 0, "x": 2}


def _place(model, problem, loc) -> int:
    d = dict(zip(problem.samples.labels, problem.samples.distance_m))
    inner = min(d[m] for m in loc.markers) if loc.markers else max(d.values())
    cand = [(s.station_m, k) for k, s in enumerate(model.springs) if s.station_m < inner]
    if not cand:
        return min(range(len(model.springs)), key=lambda k: model.springs[k].station_m)
    cj = [(st, k) for st, k in cand if model.springs[k].kind == "cj"]
    return max(cj)[1] if cj else max(cand)[1]


def nonparametric_candidate(problem, base, loc, *, n_knots: int = 5, smooth: float = 1.0) -> Effect | None:
    """The unnamed torque for ``problem`` at the place/axis ``loc`` (a :class:`Localisation` of the
    residual of fit ``base``) points to, or None when the model has no spring joint."""
    from solvers.dsnm import build_model

    model = build_model(problem.layout, spar_flex=problem.spar_flex)
    if not model.springs:
        return None
    k = _place(model, problem, loc)
    a = _AXIS_OF.get(loc.axis, 0)
    sp = model.springs[k]
    # the angle/rate range this joint sweeps in the base model (one steady run)
    st = setup_for(problem.layout, problem.corrected_driver(base.values), {**problem.nominal, **base.values},
                   [problem.effects[e] for e in base.effects], beta_s=problem.beta_s, spar_flex=problem.spar_flex)
    st.simulate(np.arange(32) / 32, problem.samples.labels, **problem.sim_kw)
    names = list(st.info.get("spring_names", ()))
    if sp.name in names:
        j = names.index(sp.name)
        qlo, qhi = float(st.info["q_min"][j, a]), float(st.info["q_max"][j, a])
        qdm = float(st.info["qd_absmax"][j, a])
    else:                                   # pragma: no cover - the base model always has the joint
        qlo, qhi, qdm = -0.05, 0.05, 1.0
    span = max(qhi - qlo, 1e-4)
    knots = tuple(np.linspace(qlo - 0.1 * span, qhi + 0.1 * span, n_knots))
    K = float(model.sK[k, a, a]) if model.sK[k, a, a] > 0 else 1.0
    t_probe = 0.05 * K * span               # a torque of 5 % of the joint's spring over its range
    qdm = max(qdm, 1e-3)
    name = f"np@{sp.name}:{'phi theta psi'.split()[a]}"
    pk = tuple(f"{name}.f{i}" for i in range(n_knots))
    pv, pq = f"{name}.cv", f"{name}.cq"
    where = joint_words(model, k)

    def hook(stp: DSNMSetup, v: Mapping[str, float], _n=sp.name, _a=a) -> None:
        vals = [float(v.get(p, 0.0)) for p in pk]
        cv, cq = float(v.get(pv, 0.0)), float(v.get(pq, 0.0))
        if any(vals):
            stp.add_term(lambda m: JointLawTerm.piecewise_linear(m, m.spring_index(_n), _a, knots, vals))
        if cv or cq:
            stp.add_term(lambda m: JointLawTerm.damping(m, m.spring_index(_n), _a, viscous=cv, quadratic=cq))

    def penalty(v: Mapping[str, float]) -> np.ndarray:
        f = np.array([float(v.get(p, 0.0)) for p in pk])
        return np.diff(f, 2) / (smooth * t_probe)

    def describe(v: Mapping[str, float]) -> dict:
        f = np.array([float(v.get(p, 0.0)) for p in pk])
        q = np.linspace(knots[0], knots[-1], 41)
        tq = np.interp(q, knots, f)
        cv, cq = float(v.get(pv, 0.0)), float(v.get(pq, 0.0))
        slope = np.polyfit(np.array(knots), f, 1)[0]
        i_peak = int(np.argmax(np.abs(f)))
        words = (f"an extra torque up to {abs(f[i_peak]):.3g} N·m at {np.degrees(knots[i_peak]):.1f}°, on average "
                 f"{'stiffening' if slope > 0 else 'softening'} the joint by {abs(slope):.3g} N·m/rad "
                 f"({100 * abs(slope) / K:.0f} % of its {K:.3g} N·m/rad)")
        if cv or cq:
            words += (f", and a rate part {cv:+.3g} N·m·s/rad·q̇ {cq:+.3g} N·m·s²/rad²·|q̇|q̇ "
                      f"({'dissipating' if cv * qdm + cq * qdm * qdm > 0 else 'feeding'} energy at the peak rate "
                      f"{qdm:.2f} rad/s)")
        return {"text": words, "curve": {"q_rad": q.tolist(), "torque_nm": tq.tolist(),
                                         "knots_rad": list(knots), "values_nm": f.tolist(), "cv": cv, "cq": cq}}

    params = tuple(Parameter(p, -40 * t_probe, 40 * t_probe, 0.0, probe=t_probe, label=f"f({np.degrees(x):.1f}°)",
                             unit="N·m") for p, x in zip(pk, knots))
    params += (Parameter(pv, -40 * t_probe / qdm, 40 * t_probe / qdm, 0.0, probe=t_probe / qdm, label="cv",
                         unit="N·m·s/rad"),
               Parameter(pq, -40 * t_probe / qdm ** 2, 40 * t_probe / qdm ** 2, 0.0, probe=t_probe / qdm ** 2,
                         label="cq", unit="N·m·s²/rad²"))
    return Effect(name, f"an unnamed generalised torque at {where} in {AXIS_WORDS[a]}",
                  "Nothing in the library explains the residual; the model is given a smooth torque of the "
                  "joint's own angle and rate there, regularised and checked on the held-out cycles, to "
                  "show what the missing physics does (it is not a named mechanism).",
                  f"Tq = f(q) + cv q̇ + cq |q̇| q̇ about {AXIS_WORDS[a]} at joint {sp.name}; f piecewise linear on "
                  f"{n_knots} knots over {np.degrees(knots[0]):.1f}…{np.degrees(knots[-1]):.1f}°, roughness-penalised.",
                  params, f"where the localisation points: {loc.summary}", dsnm=hook, place=where,
                  axis=AXIS_WORDS[a], kind="nonparametric", penalty=penalty, describe=describe)

"""The engineer's note: what is missing, the evidence, the fitted parameter, the improvement (issue 8 item 4).

:func:`diagnose` takes a benchtop recording and its rig (SPEC §10) and returns
a :class:`Diagnosis`. RMSE figures are eq. 3.34 (3-D distance, trapezoid
along the spar, % of the half span) of the model against the raw samples of
the held-out cycles; a perfect model scores the noise floor there (the
recording's own single-cycle scatter), so "within 1.3× the noise floor" means
the systematic part left is below ~0.83× the scatter.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from solvers.progress import Progress, report
from .effects import CCM_SPECS, SPAR_SPECS
from .localise import Localisation, localise
from .recording import AXES, CycleRecording, CycleSamples
from .select import FitResult, Problem, SearchResult, at_bounds, effect_size, search

__all__ = ["Finding", "Diagnosis", "diagnose", "problem_for"]


@dataclass(frozen=True, eq=False)
class Finding:
    """One accepted effect: name, title, evidence (words), where (localisation of what it explains),
    params {name: {value, half_width_95, unit, si}} (from the final model, all accepted effects fitted together), rmse before/after (held-out, % half span),
    delta_bic (training), heldout_delta_chi2, signature_share (screening), alternatives (other refits)."""

    effect: str
    title: str
    mechanism: str
    term: str
    evidence: str
    where: str
    params: dict
    rmse_pct_before: float
    rmse_pct_after: float
    delta_bic: float
    heldout_delta_chi2: float
    signature_share: float
    alternatives: list
    place: str = ""
    axis: str = ""
    kind: str = "named"
    ambiguous_with: list = field(default_factory=list)
    separation: str = ""
    at_bound: dict = field(default_factory=dict)
    #: what it changes in the final model: the largest RMS change of the markers over one cell
    #: (marker × axis × 1/20 cycle) when switched off, over that cell's single-sample scatter
    #: (``select.effect_size``; the smallest effect of interest is judged on it), and where
    size_ratio: float = float("nan")
    size_where: str = ""
    #: corrections of this effect's law in shape accepted with or after it (``SearchResult.refinements``):
    #: [{effect, title, params, delta_bic, heldout_delta_chi2, how}] — part of this finding, not effects of their own
    refined_by: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"effect": self.effect, "title": self.title, "mechanism": self.mechanism, "term": self.term,
                "evidence": self.evidence, "where": self.where, "params": self.params,
                "rmse_pct_before": self.rmse_pct_before, "rmse_pct_after": self.rmse_pct_after,
                "delta_bic": self.delta_bic, "heldout_delta_chi2": self.heldout_delta_chi2,
                "signature_share": self.signature_share, "alternatives": self.alternatives,
                "place": self.place, "axis": self.axis, "kind": self.kind, "ambiguous_with": self.ambiguous_with,
                "separation": self.separation, "at_bound": self.at_bound,
                "size_ratio_to_scatter": self.size_ratio, "size_where": self.size_where,
                "refined_by": self.refined_by}


@dataclass(frozen=True, eq=False)
class Diagnosis:
    """The diagnosis of one recording (module docstring). ``note()`` reads like an engineer's note;
    ``to_dict()`` is the SPEC §9 JSON (plus detail); ``overlay`` holds plot data:
    tau (K,), labels, recorded_mean_m, model_retuned_m, model_final_m (K, M, 3)."""

    findings: list
    noise_floor_pct: float
    rmse_pct_untuned: float
    rmse_pct_retuned: float
    rmse_pct_final: float
    at_noise_floor: bool
    unexplained: str | None
    residual_before: Localisation
    residual_after: Localisation
    retuned_params: dict
    final_params: dict
    overlay: dict
    cycles: int
    held_out_cycles: int
    evaluations: int
    seconds: float
    screened: list
    chi2_per_n_retuned: float = float("nan")
    chi2_tolerance: float = float("nan")
    dropped: list = field(default_factory=list)
    at_bound: list = field(default_factory=list)
    failed: list = field(default_factory=list)
    #: why the search stopped early (its CPU budget ran out), or None
    stopped: str | None = None
    #: candidates that paid but are below the smallest effect of interest (sentences)
    below_interest: list = field(default_factory=list)
    #: the smallest effect of interest in force ({noise_fraction, tolerances}) or None
    smallest_effect: dict | None = None
    #: effects that paid but were kept without their round's checks (the CPU budget ran out; Finding objects):
    #: in the final model, not findings
    unconfirmed: list = field(default_factory=list)

    def note(self) -> str:
        L = []
        L.append(f"Recording: {self.cycles} whole cycles ({self.held_out_cycles} held out for checking). "
                 f"Noise floor (cycle-to-cycle scatter): {self.noise_floor_pct:.2f} % of the half span.")
        tuned = ", ".join(v["text"].split(" = ")[0] for v in self.retuned_params.values())
        L.append(f"Rig's nominal model: RMSE {self.rmse_pct_untuned:.3f} %; with {tuned} re-tuned: "
                 f"{self.rmse_pct_retuned:.3f} % ({', '.join(v['text'] for v in self.retuned_params.values())}). "
                 f"Residual then: {self.residual_before.summary}; χ²/n = {self.chi2_per_n_retuned:.3f} "
                 f"(a perfect model: 1 ± {self.chi2_tolerance:.3f}).")
        if not self.findings:
            if self.at_noise_floor:
                L.append("No omitted effect is needed: re-tuning the nominal parameters brings the model to the "
                         "noise floor, and no candidate" + (" above the smallest effect of interest"
                                                           if self.below_interest else "")
                         + " improves the held-out cycles and the BIC together.")
        for i, f in enumerate(self.findings, 1):
            head = "Unnamed (not in the library, modelled without a name)" if f.kind == "nonparametric" else "Missing"
            L.append(f"{i}. {head}: {f.title}. {f.mechanism}")
            L.append(f"   Evidence: {f.evidence}")
            L.append("   Fitted: " + "; ".join(v["text"] for v in f.params.values()) + ".")
            L.append(f"   RMSE (held-out cycles) {f.rmse_pct_before:.3f} % → {f.rmse_pct_after:.3f} % "
                     f"(noise floor {self.noise_floor_pct:.3f} %); systematic part "
                     f"{_systematic(f.rmse_pct_before, self.noise_floor_pct):.3f} % → "
                     f"{_systematic(f.rmse_pct_after, self.noise_floor_pct):.3f} %.")
        for t in self.dropped:
            L.append(f"Dropped: {t}.")
        for t in self.at_bound:
            L.append(f"At a bound: {t}.")
        for t in self.failed:
            L.append(f"Not assessed: {t}.")
        for t in self.below_interest:
            L.append(f"Below the smallest effect of interest: {t}.")
        for f in self.unconfirmed:
            L.append(f"Paid but unconfirmed (the CPU budget ran out before its round's checks; in the final model, "
                     f"not a finding — rerun with more CPU to confirm or reject it): {f.title}; "
                     + "; ".join(v["text"] for v in f.params.values()) + ".")
        if self.stopped:
            L.append(f"Stopped early: {self.stopped}.")
        if self.unexplained:
            L.append(f"Unexplained: {self.unexplained}")
        elif self.findings:
            L.append(f"After the fix the model is at the noise floor ({self.rmse_pct_final:.2f} % vs "
                     f"{self.noise_floor_pct:.2f} %); nothing significant remains.")
        return "\n".join(L)

    def to_dict(self) -> dict:
        return {
            "findings": [f.to_dict() for f in self.findings],
            "noise_floor_pct": self.noise_floor_pct,
            "unexplained": self.unexplained,
            "rmse_pct_untuned": self.rmse_pct_untuned,
            "rmse_pct_retuned": self.rmse_pct_retuned,
            "rmse_pct_final": self.rmse_pct_final,
            "at_noise_floor": self.at_noise_floor,
            "residual_before": self.residual_before.to_dict(),
            "residual_after": self.residual_after.to_dict(),
            "retuned_params": self.retuned_params,
            "final_params": self.final_params,
            "screened": self.screened,
            "cycles": self.cycles,
            "held_out_cycles": self.held_out_cycles,
            "evaluations": self.evaluations,
            "seconds": self.seconds,
            "chi2_per_n_retuned": self.chi2_per_n_retuned,
            "dropped": list(self.dropped),
            "at_bound": list(self.at_bound),
            "failed": list(self.failed),
            "stopped": self.stopped,
            "below_interest": list(self.below_interest),
            "smallest_effect": self.smallest_effect,
            "unconfirmed": [f.to_dict() for f in self.unconfirmed],
            "note": self.note(),
        }


def problem_for(recording, rig, *, sim_samples: int = 128, sim_kw=None, structural: bool = True,
                spar_flex: bool | None = None) -> Problem:
    """A DSNM-backed :class:`Problem` from a kinematics ``Recording`` (or a :class:`CycleRecording`)
    and a parsed ``rig/1`` :class:`Rig`. The baseline holds what the rig states: the spar of the
    rig's modulus and diameter is flexible (3R joints, eq. 3.28) on every rig, its Es re-tuned
    (with βs on a solid spar; with the CJ's kφφ, ka, φsc, βc on a CCM rig).

    ``spar_flex=False`` overrides that with a rigid spar (a CCM rig only: the CJ is then the only
    compliance and Es is not a parameter) — for a spar known to be far stiffer than its CJ, and for
    tests whose claim does not involve the spar (a rigid-spar run costs ~⅓ of a 3R one)."""
    from geometry.wing import layout_from_rig

    cr = recording if isinstance(recording, CycleRecording) else CycleRecording(recording, rig)
    rig = cr.rig
    flex = True if spar_flex is None else bool(spar_flex)
    if not flex and rig.ccm is None:
        raise ValueError("spar_flex = False: a solid-spar rig (ccm: null) has no compliance left to diagnose "
                         "on a rigid spar; allowed: None or True for it")
    beta_s = float(rig.spar_beta_s if rig.spar_beta_s is not None else 0.0014)
    c = rig.ccm
    if c is None:
        nominal = {"spar_es_rel": 1.0, "spar_beta_s": beta_s}
        specs = SPAR_SPECS
    else:
        ks = np.asarray(c.ks_nm_per_rad, float)
        ka = np.asarray(c.ka_rel, float)
        ks = float(ks if ks.ndim == 0 else ks.reshape(-1)[0])
        ka = float(ka if ka.ndim == 0 else ka.reshape(-1)[0])
        nominal = {"ks_nm_per_rad": ks, "ka_rel": ka, "phi_sc_rad": float(c.phi_sc_rad), "beta_c_s": float(c.beta),
                   "spar_es_rel": 1.0}
        specs = CCM_SPECS if flex else tuple(sp for sp in CCM_SPECS if sp.name != "spar_es_rel")
        if not flex:
            del nominal["spar_es_rel"]
    samples = cr.samples
    layout = layout_from_rig(rig.to_dict())
    if not any(st == 0.0 for _, st in layout.markers):
        raise ValueError(f"rig markers {dict(rig.markers)}: one marker must sit at the wing root (station 0 m)")
    p = Problem(samples, layout, nominal, beta_s=beta_s, sim_samples=sim_samples, sim_kw=sim_kw,
                nominal_specs=specs, spar_flex=flex)
    if structural:
        from .effects.structural import structural_candidates

        p.add_effects(structural_candidates(layout, spar_flex=flex))
    return p


def _systematic(rmse_pct: float, floor_pct: float) -> float:
    """The part of an RMSE against raw samples that the noise floor does not account for."""
    return math.sqrt(max(rmse_pct ** 2 - floor_pct ** 2, 0.0))


def _param_entries(problem: Problem, values: dict, hw: dict, names) -> dict:
    out = {}
    for n in names:
        sp = problem.spec(n)
        v = float(values[n])
        h = float(hw.get(n, float("nan")))
        out[n] = {"value": v * sp.report_scale, "half_width_95": h * sp.report_scale if math.isfinite(h) else None,
                  "unit": sp.report_unit or sp.unit, "si": v, "text": sp.fmt(v, h),
                  "bounds": [sp.lower, sp.upper]}
    return out


def _explained_where(problem: Problem, before: FitResult, after: FitResult) -> Localisation:
    s = problem.samples
    d = after.pred_m - before.pred_m
    d[~np.isfinite(s.y_m)] = np.nan
    return localise(d, s.tau, s.sigma_m, s.phase_tau, s.labels, s.distance_m, mean_params=2 * s.mean_harmonics + 1)


def _why_wins(e, dbic: float, dheld: float, alts: list, base: FitResult, problem: Problem) -> str:
    """One sentence on why the accepted effect beats its rivals (and the damping already re-tuned)."""
    if not alts:
        return ""
    best = min(alts, key=lambda a: a["delta_bic"])
    damping = [a for a in alts if a["effect"] in ("mass_damping", "joint_friction")]
    txt = (f" {e.title[0].upper() + e.title[1:]} wins: ΔBIC {dbic:+.1f} against {best['delta_bic']:+.1f} for the best "
           f"rival ({best['title']}), held-out Δχ² {dheld:+.1f} against {best['heldout_delta_chi2']:+.1f}.")
    if damping and e.name == "aero_drag":
        which = "βc" if "beta_c_s" in base.values else "βs"
        bc = base.values.get("beta_c_s", base.values.get("spar_beta_s"))
        txt += (f" The damping-only explanation was tried: {which} re-tuned (to {bc:.3g} s) in the base fit and "
                f"mass-proportional damping on top; damping is linear in velocity and cannot take the "
                f"|vn|·vn shape (largest at the outboard markers at mid-stroke) that drag has.")
    return txt


def _verdict(dbic: float, dheld: float, bic_margin: float, held_margin: float, winner: bool) -> str:
    if winner:
        return "accepted"
    why = []
    if not dbic < -bic_margin:
        why.append(f"BIC not lowered by more than {bic_margin:g}")
    if not dheld < -held_margin:
        why.append(f"held-out χ² not lowered by more than {held_margin:g}")
    return "rejected: " + ("; ".join(why) if why else "a better candidate won")


def build_diagnosis(problem: Problem, res: SearchResult, seconds: float, *, bic_margin: float = 10.0,
                    heldout_margin: float = 10.0) -> Diagnosis:
    s = problem.samples
    pct = s.pct
    findings = []
    dropped_notes = []
    at_bound_notes = []
    nonparam_curves: dict = {}
    refined: list = []            # (step, refinement, the effect it refines, how)
    for st in res.steps:
        for old, without in st.dropped.items():
            dropped_notes.append(
                f"{problem.effects[old].title} (accepted earlier) was dropped once {problem.effects[st.accepted].title} "
                f"was in: without it ΔBIC {without.bic - st.refits[st.accepted].bic:+.1f}, held-out Δχ² "
                f"{without.chi2_held - st.refits[st.accepted].chi2_held:+.1f} — it no longer pays")
        if st.accepted is None:
            continue
        parts = problem.effects[st.accepted].parts
        if st.accepted in res.refinements:          # reported with the effect whose law it corrects
            refined.append((st, st.accepted, res.refinements[st.accepted], "accepted after it"))
            continue
        if parts:                                    # a compound: the effect, its law part of its finding
            if parts[0] not in res.accepted:
                continue
            if res.refinements.get(parts[1]) == parts[0]:
                refined.append((st, parts[1], parts[0], "fitted together with it"))
        elif st.accepted not in res.accepted:
            continue
        e = problem.effects[parts[0] if parts else st.accepted]
        fr = st.refits[st.accepted]
        base = st.base
        scr = {c.effect: c for c in st.screening}
        if st.accepted not in scr:          # the nonparametric term is fitted, not screened
            from .select import Candidate
            scr[st.accepted] = Candidate(st.accepted, 0.0, 0.0, {})
        dbic = fr.bic - base.bic
        dheld = fr.chi2_held - base.chi2_held
        alts = []
        for n, ar in st.refits.items():
            if n == st.accepted:
                continue
            ad, ah = ar.bic - base.bic, ar.chi2_held - base.chi2_held
            alts.append({"effect": n, "title": problem.effects[n].title, "delta_bic": ad, "heldout_delta_chi2": ah,
                         "rmse_pct_after": pct(ar.rmse_held_m),
                         "params": {k: v["text"] for k, v in _param_entries(problem, ar.values, ar.half_width,
                                                                              problem.effects[n].param_names()).items()},
                         "verdict": _verdict(ad, ah, bic_margin, heldout_margin, False) if ar.stopped_early is None
                         else f"rejected: its refit could not come near the winner ({ar.stopped_early})"})
        where = _explained_where(problem, base, fr)
        ranked = [c.effect for c in st.screening]
        rank_txt = ", ".join(f"{problem.effects[c.effect].title} {c.predicted_dchi2:.0f}" for c in st.screening[:3])
        alt_txt = "; ".join(f"{a['title']}: ΔBIC {a['delta_bic']:+.1f}, held-out Δχ² {a['heldout_delta_chi2']:+.1f} "
                            f"({a['verdict']})" for a in alts)
        retuned_txt = ", ".join(v["text"] for v in _param_entries(problem, fr.values, fr.half_width,
                                                                   [p.name for p in problem.nominal_specs]).values())
        evidence = (f"residual after re-tuning: {st.localisation.summary}. The predicted signature of "
                    f"{e.title} ({e.signature}) explains Δχ² ≈ {scr[st.accepted].predicted_dchi2:.0f} of it "
                    f"(screening, best first: {rank_txt}). Refit with every nominal parameter re-tuned "
                    f"({retuned_txt}): ΔBIC {dbic:+.1f} on the training cycles, Δχ² {dheld:+.1f} on the held-out "
                    f"cycles. What it changes: {where.summary}."
                    + (f" Rivals refitted the same way — {alt_txt}." if alts else "")
                    + _why_wins(e, dbic, dheld, alts, st.base, problem))
        # the fitted values are the final model's (every accepted effect and nominal parameter fitted
        # together): an effect accepted first absorbs part of a later one until that is added
        own = _param_entries(problem, res.final.values, res.final.half_width, e.param_names())
        if res.final is not fr:
            at_acc = "; ".join(v["text"] for v in _param_entries(problem, fr.values, fr.half_width, e.param_names()).values())
            evidence += (f" Fitted alone when it was accepted: {at_acc}; the values below are from the final "
                         f"model with every accepted effect.")
        bound = {n: side for n, side in at_bounds(problem, res.final).items() if n in e.param_names()}
        for n, (old, new) in st.widened.items():
            evidence += (f" {problem.spec(n).label} reached its bound [{old[0]:.3g}, {old[1]:.3g}]; the bound was "
                         f"widened to [{new[0]:.3g}, {new[1]:.3g}] and the model refitted.")
        for n, side in bound.items():
            at_bound_notes.append(f"{problem.spec(n).label} of {e.title} sits at its {side} bound "
                                  f"({res.final.values[n]:.3g}): the effect's form may not be the right one")
            own[n]["at_bound"] = side
        if e.describe is not None:
            shape = e.describe(res.final.values)
            evidence += f" Its fitted shape: {shape['text']}."
            nonparam_curves[e.name] = shape["curve"]
        amb = list(st.ambiguous)
        sep = ""
        if amb:
            sep = _separation(problem, fr, st.refits[amb[0]], st.accepted, amb[0])
            evidence += (" The data cannot tell it from " + " or ".join(problem.effects[a].title for a in amb)
                         + f" (ΔBIC within {st.refits[amb[0]].bic - fr.bic:.1f}). {sep}")
        try:
            size, size_where = effect_size(problem, res.final, e.name)
        except Exception:  # noqa: BLE001 — the report must not fail on a measure of size (e.g. the budget)
            size, size_where = float("nan"), ""
        f = Finding(e.name, e.title if not amb else " or ".join([e.title] + [problem.effects[a].title for a in amb]),
                    e.mechanism, e.term, evidence, where.summary, own,
                    pct(base.rmse_held_m), pct(fr.rmse_held_m), float(dbic), float(dheld),
                    float(scr[st.accepted].score), alts, e.place, e.axis, e.kind, amb, sep, bound, size, size_where)
        par = res.forms.get(st.accepted)
        if par is not None:          # the effect it refines, in its form (the registry's form dropped)
            ep = problem.effects[par]
            f = replace(f, effect=par, title=f"{ep.title}, in the form of {_shape_words(e)}",
                        mechanism=f"{ep.mechanism} {e.mechanism}", kind=ep.kind,
                        evidence=f.evidence + (f" It corrects the shape of {ep.title}, accepted before it; that "
                                               f"effect's registry form ({ep.term}) no longer paid with it in the "
                                               f"model and was dropped: this is {ep.title} in this form."),
                        refined_by=[{"effect": e.name, "title": e.title, "params": own, "delta_bic": float(dbic),
                                     "heldout_delta_chi2": float(dheld), "how": "in place of its registry form"}])
        findings.append(f)
    findings = _with_refinements(problem, res, findings, refined)
    # kept without their round's checks (the budget): apart from the findings; a refinement stays in its
    # effect's finding, marked
    unconfirmed = [f for f in findings if f.effect in res.unconfirmed]
    findings = [f for f in findings if f.effect not in res.unconfirmed]
    for i, f in enumerate(findings):
        late = [r for r in f.refined_by if r["effect"] in res.unconfirmed]
        if late:
            for r in late:
                r["unconfirmed"] = True
            findings[i] = replace(f, title=f"{f.title} (that correction unconfirmed: the CPU budget ran out before "
                                           f"its round's checks)")
    final = res.final
    last = res.steps[-1]
    unexplained = None
    if not res.at_noise_floor or res.localisation_final.significant:
        best = ""
        if last.refits:
            n, fr = min(last.refits.items(), key=lambda kv: kv[1].bic)
            best = (f" The best remaining candidate, {problem.effects[n].title}, gives ΔBIC {fr.bic - last.base.bic:+.1f} "
                    f"and held-out Δχ² {fr.chi2_held - last.base.chi2_held:+.1f} — not enough.")
        elif last.screening:
            c = last.screening[0]
            best = (f" No candidate's signature explains enough of it to be worth a refit (best: "
                    f"{problem.effects[c.effect].title}, Δχ² ≈ {c.predicted_dchi2:.0f}).")
        ratio = final.chi2_train / max(final.n_train, 1)
        unexplained = (f"{res.localisation_final.summary} remains (χ²/n = {ratio:.2f}); nothing in the library "
                       f"explains it.{best}")
    failed = [f"{problem.effects[n].title if n in problem.effects else n}: the simulation stalled or diverged "
              f"({msg})" for n, msg in res.failed.items()]
    tau = np.linspace(0, 1, 101)[:-1]
    overlay = {"tau": tau, "labels": list(s.labels), "axes": list(AXES),
               "recorded_mean_m": s.mean_at(tau),
               "model_retuned_m": problem.predict_at(res.retuned.values, (), tau),
               "model_final_m": problem.predict_at(final.values, final.effects, tau),
               "nonparametric": nonparam_curves}
    nominal_names = [p.name for p in problem.nominal_specs]
    screened = [{"effect": c.effect, "predicted_dchi2": c.predicted_dchi2, "share": c.score}
                for c in (res.steps[0].screening if res.steps else [])]
    return Diagnosis(findings, s.noise_floor_pct, pct(res.nominal_untuned.rmse_held_m), pct(res.retuned.rmse_held_m),
                     pct(final.rmse_held_m), res.at_noise_floor, unexplained, res.steps[0].localisation,
                     res.localisation_final,
                     {k: v for k, v in _param_entries(problem, res.retuned.values, res.retuned.half_width, nominal_names).items()},
                     _param_entries(problem, final.values, final.half_width, [n for n in final.names
                                                                    if not n.startswith(("driver_", "origin_"))]),
                     overlay, s.n_cycles, int(np.unique(s.cycle[problem.held]).size), problem.n_evaluations,
                     float(seconds), screened, res.retuned.chi2_train / res.retuned.n_train,
                     3.0 * math.sqrt(2.0 / res.retuned.n_train), dropped_notes, at_bound_notes, failed,
                     res.stopped, list(res.below_interest.values()),
                     None if (rule := res.smallest_effect) is None else
                     {"noise_fraction": rule.noise_fraction,
                      "tolerances": dict(sorted({p.name: rule.tolerance(p) for e in problem.effects.values()
                                                 for p in e.params if p.tolerance > 0 or p.name in rule.tolerances
                                                 }.items()))}, unconfirmed=unconfirmed)


def _shape_words(e) -> str:
    """A refinement's form in words without its place (it acts where the effect it refines does)."""
    return e.title[:-len(" at " + e.place)] if e.place and e.title.endswith(" at " + e.place) else e.title


def _with_refinements(problem: Problem, res: SearchResult, findings: list, refined: list) -> list:
    """The findings with each accepted refinement folded into the finding of the effect whose law it corrects
    (title "…, its shape corrected by …", its parameters beside the effect's, its evidence appended)."""
    by_name = {f.effect: i for i, f in enumerate(findings)}
    for st, r, par, how in refined:
        i = by_name.get(par)
        if i is None:
            continue
        f = findings[i]
        er = problem.effects[r]
        fr = st.refits[st.accepted]
        dbic, dheld = fr.bic - st.base.bic, fr.chi2_held - st.base.chi2_held
        own = _param_entries(problem, res.final.values, res.final.half_width, er.param_names())
        words = _shape_words(er)
        entry = {"effect": r, "title": er.title, "params": own, "delta_bic": float(dbic),
                 "heldout_delta_chi2": float(dheld), "how": how}
        txt = (f" Its shape corrected by {words} ({how}"
               + (f": ΔBIC {dbic:+.1f}, held-out Δχ² {dheld:+.1f} against the model with "
                  f"{problem.effects[par].title} in its own form" if how == "accepted after it" else
                  ": the effect and its law refitted as one candidate")
               + "; " + "; ".join(v["text"] for v in own.values()) + ").")
        findings[i] = replace(f, title=f"{f.title}, its shape corrected by {words}",
                              params={**f.params, **own}, evidence=f.evidence + txt,
                              refined_by=f.refined_by + [entry])
    return findings


def _separation(problem: Problem, a: FitResult, b: FitResult, na: str = "", nb: str = "") -> str:
    """What would separate two models the data cannot tell apart (effects ``na``, ``nb``): where their
    predictions differ most (marker, axis, phase), and the measurement that would tell them apart — a marker
    fixed to the rig when one of them acts on the measurement only (a camera rotation moves such a marker, a
    change of the dynamics does not), a marker at each one's place when they act at different places, more
    cycles, another flapping frequency."""
    s = problem.samples
    d = a.pred_m - b.pred_m
    d[~np.isfinite(s.y_m)] = np.nan
    loc = localise(d, s.tau, s.sigma_m, s.phase_tau, s.labels, s.distance_m, mean_params=2 * s.mean_harmonics + 1)
    mk = loc.markers[-1] if loc.markers else s.labels[-1]
    ea, eb = problem.effects.get(na), problem.effects.get(nb)
    extra = ""
    if ea is not None and eb is not None:
        meas = [e for e in (ea, eb) if e.dsnm is None]
        if len(meas) == 1:
            extra = (f"a marker fixed to the rig frame (on the clamp or the driver's arm, which {meas[0].title} moves "
                     "and a change of the wing's dynamics does not), ")
        elif ea.place and eb.place and ea.place != eb.place:
            extra = f"a marker at {ea.place} and one at {eb.place}, "
    return (f"They differ most at {', '.join(loc.markers)} in {loc.axis}, {loc.phases and 'at ' + '/'.join(loc.phases)} "
            f"(peak {loc.peak_ratio:.2f}× the single-sample scatter): {extra}a marker beyond {mk}, more cycles, or a "
            f"recording at another flapping frequency (the two laws scale differently with speed and amplitude) would "
            f"separate them.")


def diagnose(recording, rig, *, candidates=None, structural: bool = True, progress: Progress | None = None,
             spar_flex: bool | None = None, smallest_effect="default", **kw) -> Diagnosis:
    """Diagnose a benchtop ``recording`` (kinematics Recording or :class:`CycleRecording`) against its ``rig``
    (parsed rig/1). ``structural``: also the candidates generated from the model's structure (screened
    when no named effect pays); ``spar_flex``: see :func:`problem_for`; ``kw`` go to
    :func:`~solvers.identify.select.search` (``cpu_budget_s``: the search's cost bound; ``smallest_effect``:
    the smallest effect of interest, :class:`~solvers.identify.select.SmallestEffect` — default its
    defaults, None: statistics alone)."""
    from .select import SmallestEffect

    rule = SmallestEffect.of(smallest_effect)            # bad values fail here, before any work
    t0 = time.perf_counter()
    report(progress, 0.0, "cycles and noise floor")
    problem = problem_for(recording, rig, structural=structural, spar_flex=spar_flex)
    if kw.get("cpu_budget_s") is not None:
        # the search's first model run, done before its CPU budget starts: on a fresh install it compiles
        # the numba kernels (≈ 25 s CPU once; later processes load them from the cache in ≈ 1 s), a one-off
        # cost that is not the search's. The run is cached, so the search does not repeat it.
        report(progress, 0.04, "first model run (compiles the DSNM kernels on a fresh install, once)")
        problem.predict({**{sp.name: sp.absent for sp in problem.nominal_specs},
                         **{sp.name: 0.0 for sp in problem.driver_specs}})
    res = search(problem, candidates=candidates, progress=progress, structural=structural, smallest_effect=rule, **kw)
    return build_diagnosis(problem, res, time.perf_counter() - t0)

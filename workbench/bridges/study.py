"""Studies (solvers.optimize): study files, the GUI's study builder, the study job, the archive's live state, the APOF and the designs of records."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import numpy as np

from solvers.progress import Progress, report

from .ccm import default_design_dict, design_from_ui, design_to_ui
from .common import _module, json_copy

def optimize_module():
    return _module("solvers.optimize")


def study_files(folder: str | Path) -> tuple[str, ...]:
    """Study file names (``*.study.json``) in ``folder``, sorted."""
    return tuple(sorted(p.name for p in Path(folder).glob("*.study.json") if p.is_file()))


def study_doc_with(doc: dict, *, population: int | None = None, generations: int | None = None,
                   archive: str | None = None, family: str | None = None, variables: list | None = None,
                   objectives: list | None = None, name: str | None = None) -> dict:
    """A study file dict with the GUI's edits applied, validated by ``solvers.optimize.parse_study``
    (raises ValueError naming the field)."""
    d = json_copy(doc)
    if name is not None:
        d["name"] = name
    if family is not None:
        d["family"] = family
    if variables is not None:
        d["variables"] = variables
    if objectives is not None:
        d["objectives"] = objectives
    if population is not None or generations is not None:
        b = dict(d.get("budget", {}))
        if population is not None:
            b["population"] = int(population)
        if generations is not None:
            b["generations"] = int(generations)
        d["budget"] = b
    if archive is not None:
        d["archive"] = archive
    optimize_module().parse_study(d, where="study (from the GUI)")
    return d


_TERM = None


def parse_linear_constraints(text: str) -> list:
    """Linear constraints typed one per line as ``-1 rc_mm + 0.5*rt_mm <= -1`` → the study
    file's ``constraints.linear`` list ({coefficients: {var: c}, upper}). Raises ValueError
    naming the line."""
    import re
    global _TERM
    if _TERM is None:
        _TERM = re.compile(r"([+-]?)((?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)?\*?([A-Za-z_]\w*)")
    out = []
    for k, line in enumerate((text or "").splitlines(), 1):
        s = line.replace(" ", "").replace("\u2212", "-").replace("≤", "<=")
        if not s:
            continue
        if s.count("<=") != 1:
            raise ValueError(f"linear constraint line {k} = {line.strip()!r}: write it as  a*x + b*y <= c")
        lhs, rhs = s.split("<=")
        try:
            upper = float(rhs)
        except ValueError:
            raise ValueError(f"linear constraint line {k}: right-hand side {rhs!r} is not a number") from None
        pos, coef = 0, {}
        for m in _TERM.finditer(lhs):
            if m.start() != pos or (pos > 0 and not m.group(1)):
                break
            c = float(m.group(2)) if m.group(2) else 1.0
            coef[m.group(3)] = coef.get(m.group(3), 0.0) + (-c if m.group(1) == "-" else c)
            pos = m.end()
        if pos != len(lhs) or not coef:
            raise ValueError(f"linear constraint line {k} = {line.strip()!r}: the left side must be terms like "
                             f"-1*rc_mm + 0.5*rt_mm")
        out.append({"coefficients": coef, "upper": upper})
    return out


def linear_constraints_text(linear: list) -> str:
    """Inverse of :func:`parse_linear_constraints` (exact: floats by repr)."""
    rows = []
    for c in linear or []:
        terms = " + ".join(f"{float(v)!r}*{k}" for k, v in c["coefficients"].items()).replace("+ -", "- ")
        rows.append(f"{terms} <= {float(c['upper'])!r}")
    return "\n".join(rows)


def study_doc_from_form(form: dict, template: Optional[dict] = None) -> dict:
    """The study file dict of the Study tab's builder, validated by ``solvers.optimize.parse_study``.

    form: name, family, family_params (dict), variables [(name, lower, upper)], objectives
    [{output, scaling, duality, cutoff (None: ∞), weight}], penalties [{output, scaling,
    cutoff}], nonlinear [family constraint names], linear (text, :func:`parse_linear_constraints`),
    population, generations, max_evaluations (None), seed, stall_generations, spread_tolerance
    (None: no convergence rule), archive (None: NAME.archive.jsonl). Fields the builder does not
    show (description, operators, surrogate, duplicate_tolerance) come from ``template``.
    """
    t = dict(template or {})
    name = str(form["name"]).strip()
    d: dict = {"schema": "study/1", "name": name}
    if t.get("description"):
        d["description"] = t["description"]
    d["family"] = form["family"]
    if form.get("family_params"):
        d["family_params"] = dict(form["family_params"])
    d["variables"] = [{"name": n, "lower": float(lo), "upper": float(hi)} for n, lo, hi in form["variables"]]
    d["objectives"] = [dict(o) for o in form["objectives"]]
    if form.get("penalties"):
        d["penalties"] = [dict(p) for p in form["penalties"]]
    cons = {}
    lin = parse_linear_constraints(form.get("linear", ""))
    if lin:
        cons["linear"] = lin
    if form.get("nonlinear"):
        cons["nonlinear"] = list(form["nonlinear"])
    if cons:
        d["constraints"] = cons
    b = {"population": int(form["population"]), "generations": int(form["generations"])}
    if form.get("max_evaluations") is not None:
        b["max_evaluations"] = int(form["max_evaluations"])
    d["budget"] = b
    d["convergence"] = (None if form.get("spread_tolerance") is None else
                        {"stall_generations": int(form["stall_generations"]),
                         "spread_tolerance": float(form["spread_tolerance"])})
    for k in ("duplicate_tolerance", "operators", "surrogate"):
        if k in t:
            d[k] = json_copy(t[k])
    d["seed"] = int(form["seed"])
    d["archive"] = form.get("archive") or f"{name or 'study'}.archive.jsonl"
    optimize_module().parse_study(d, where="study (built in the GUI)")
    return d


def study_template(folder: str | Path, family: str, current: Optional[dict] = None) -> Optional[dict]:
    """A study to pre-fill the builder for ``family``: the current study if it is of that
    family, else the first study file of that family in ``folder``, else None."""
    if current is not None and current.get("family") == family:
        return current
    from solvers.io import read_json
    for n in study_files(folder):
        try:
            doc = read_json(Path(folder) / n)
        except (ValueError, OSError):
            continue
        if isinstance(doc, dict) and doc.get("family") == family:
            return doc
    return None


def run_study_job(study_path: str, resume: bool, workers: int | None, dask: str | None, *,
                  progress: Progress | None = None) -> dict:
    """Job: run (or resume) a study file; returns ``StudyResult.to_dict()``.

    Killing the job's process is the pause: the archive and checkpoint written per
    generation stay, and ``resume=True`` continues from them (solvers.optimize).
    """
    report(progress, 0.0, "resuming the study" if resume else "starting the study")
    res = optimize_module().run_study_file(study_path, resume=resume, workers=workers, dask=dask,
                                           progress=progress)
    return res.to_dict()


@dataclass(frozen=True)
class StudyState:
    """What the Study panel shows of an archive (read from disk; any process may be writing it).

    generation: highest generation with a record (−1: none); evaluations: model calls
    (ok + failed); cache_hits: duplicate records (reused, not evaluated); infeasible;
    failed; spread: last front-spread Δ of the checkpoint (eq. B.1; None before two
    generations); hypervolume of the unpenalised non-dominated F (composed objectives)
    against ``ref_point`` (None: fewer than one such point); records: the intact records.
    """

    generation: int
    evaluations: int
    cache_hits: int
    infeasible: int
    failed: int
    spread: Optional[float]
    stop_reason: Optional[str]
    hypervolume: Optional[float]
    ref_point: Optional[tuple]
    records: tuple
    problems: str = ""


def read_study_state(archive_path: str | Path, ref_point: Optional[tuple] = None) -> StudyState:
    """Read an archive (+ its checkpoint) into a :class:`StudyState`.

    ``ref_point``: hypervolume reference in F space; None → 1.1 × the per-objective
    maximum of the unpenalised F seen so far (decision: the nadir grows with the study,
    so compare hypervolumes only at a fixed ref_point, which the panel keeps once set).
    """
    from solvers.io import read_json
    from solvers.optimize.archive import read_archive
    p = Path(archive_path)
    if not p.exists():
        return StudyState(-1, 0, 0, 0, 0, None, None, None, ref_point, ())
    c = read_archive(p)
    recs = c.records
    st = {s: 0 for s in ("ok", "failed", "duplicate", "infeasible")}
    for r in recs:
        st[r["status"]] = st.get(r["status"], 0) + 1
    gen = max((int(r["gen"]) for r in recs), default=-1)
    spread = stop = None
    cp = p.with_name(p.name + ".checkpoint.json")
    if cp.exists():
        try:
            ck = read_json(cp)
            hist = ck.get("spread_history") or []
            spread = float(hist[-1]) if hist else None
            stop = ck.get("stop_reason")
        except (ValueError, OSError):
            pass
    F = np.array([r["F"] for r in recs if r["status"] == "ok" and r.get("F") is not None
                  and (r.get("penalty") or 0.0) <= 0.0], dtype=float)
    hv = None
    if len(F):
        from solvers.insight import nondominated_mask
        if ref_point is None:
            hi = F.max(axis=0)
            ref_point = tuple(float(v + 0.1 * abs(v) + 1e-12) for v in hi)
        P = F[nondominated_mask(F)]
        P = P[np.all(P < np.asarray(ref_point), axis=1)]
        if len(P):
            from pymoo.indicators.hv import HV
            hv = float(HV(ref_point=np.asarray(ref_point, float))(P))
        else:
            hv = 0.0
    n_runs = st["ok"] + st["failed"] + st.get("screened", 0)     # screened: multi-fidelity search runs
    return StudyState(gen, n_runs, st["duplicate"], st["infeasible"], st["failed"], spread, stop,
                      hv, ref_point, tuple(recs), c.message())


def apof_records(records, spec) -> list:
    """The aggregated Pareto-optimal front (solvers.insight.apof) of a study's records."""
    from solvers.insight import apof
    xl = np.array([v.lower for v in spec.variables])
    xu = np.array([v.upper for v in spec.variables])
    return list(apof(list(records), spec.duplicate_tolerance, xl, xu))


def study_design_kind(family: str) -> str:
    """"ccm" (a CCM design: its solid can be shown), "dsnm" (a wing: its kinematics animate) or "other"."""
    if family.startswith("dsnm"):
        return "dsnm"
    if family.startswith(("btscm", "fscm")):
        return "ccm"
    return "other"


def ccm_design_of_record(family: str, params: dict, inputs: dict) -> dict:
    """The CCMDesign dict of a CCM-study record (inputs in deg/mm; gap/clearance from the
    inputs, else the family parameters, else the default design's)."""
    kind = "fscm" if family.startswith("fscm") else "btscm"
    base_kind, base = design_to_ui(default_design_dict())
    v = dict(base)
    for k in ("phi_c_deg", "phi_j_deg", "theta_a_deg", "rc_mm", "rt_mm", "gap_mm", "clearance_mm"):
        if k in inputs:
            v[k] = float(inputs[k])
        elif k in params:
            v[k] = float(params[k])
    if "gap_mm" in inputs or "gap_mm" in params:
        v.setdefault("clearance_mm", v["gap_mm"])
    return design_from_ui(kind, v).to_dict()


#: study families whose records are CCM FE results (solvers.optimize.families.ccm_fe)
FE_FAMILIES = ("btscm_fe", "fscm_fe")


def fe_result_of_record(spec: Any, rec: dict, archive_rel: str) -> Optional[dict]:
    """The session result reference (``results["fe"]``) of an FE-study record's FE result, or None
    when the study is not on the FE (``FE_FAMILIES``) or the record has no outputs.

    The record is the result: its file is the study's archive (``archive_rel``, relative to the
    sessions folder), its summary the case, moments, mesh sizes (mm; None = mesher default) and
    load steps it ran with (a confirmation run's parameters for ``fidelity`` "confirm"), the tip
    rotations (deg), the peak von Mises stress (Pa) and mass (kg), and the CCM design (SI dict)."""
    if spec.family not in FE_FAMILIES or rec.get("status") != "ok" or not rec.get("outputs"):
        return None
    params = dict(spec.family_params)
    if rec.get("fidelity") == "confirm" and spec.confirm:
        params.update(spec.confirm.get("family_params") or {})
    o = rec["outputs"]
    return {"kind": "fe-study", "file": archive_rel, "summary": json_copy({
        "study": spec.name, "design_id": int(rec["id"]), "fidelity": rec.get("fidelity") or "search",
        "case": str(params.get("case", "upstroke")), "moment_nm": float(params.get("moment_nm", 0.635)),
        "sweep_moment_nm": float(params.get("sweep_moment_nm", 0.1)), "n_steps": int(params.get("n_steps", 10)),
        "mesh_mm": [params.get(k) for k in ("size_mm", "hinge_size_mm", "gap_size_mm")],
        "tip_deg": {"phi": float(o["phi_tip_deg"]), "theta": float(o["theta_tip_deg"]), "psi": float(o["psi_tip_deg"])},
        "peak_von_mises_pa": float(o["peak_von_mises_pa"]), "mass_kg": float(o["mass_kg"]),
        "design": ccm_design_of_record(spec.family, params, rec["inputs"])})}


def dsnm_layout_of_record(params: dict, inputs: dict) -> dict:
    """The WingLayout dict of a DSNM-study record (solvers.optimize.dsnm_family.layout_for)."""
    from solvers.optimize.dsnm_family import layout_for
    return layout_for(inputs, params).to_dict()


@dataclass(frozen=True)
class LoadedStudy:
    """The study the Study tab shows, as other tabs see it (published as ``"study"``): its spec
    (``solvers.optimize.parse_study``), the archive's :class:`StudyState` and objective names."""

    spec: Any
    state: Optional[StudyState]
    objectives: tuple

    def record(self, rid: Optional[int]) -> Optional[dict]:
        """The archive record with id ``rid`` (None when absent)."""
        if rid is None or self.state is None:
            return None
        return next((r for r in self.state.records if int(r["id"]) == int(rid)), None)


def study_history(records, ref_point: Optional[tuple]) -> dict:
    """The study's progress per generation g = 0 … G, over all intact records with gen ≤ g:
    hypervolume of the unpenalised non-dominated composed objectives F against ``ref_point``
    (the same fixed point as :func:`read_study_state`; 0 when no point is inside it) and the best
    (lowest) F of each objective. Returns {"generation": [g], "hypervolume": [..], "best": [[F_j per g]]}."""
    ok = [r for r in records if r["status"] == "ok" and r.get("F") is not None and (r.get("penalty") or 0.0) <= 0.0]
    gens = sorted({int(r["gen"]) for r in records})
    out = {"generation": gens, "hypervolume": [], "best": []}
    if not ok or ref_point is None:
        out["hypervolume"] = [None] * len(gens)
        return out
    from pymoo.indicators.hv import HV
    from solvers.insight import nondominated_mask
    ref = np.asarray(ref_point, float)
    hv = HV(ref_point=ref)
    G = np.array([int(r["gen"]) for r in ok])
    F = np.array([r["F"] for r in ok], float)
    for g in gens:
        Fg = F[G <= g]
        if not len(Fg):
            out["hypervolume"].append(0.0)
            out["best"].append([None] * F.shape[1])
            continue
        P = Fg[nondominated_mask(Fg)]
        P = P[np.all(P < ref, axis=1)]
        out["hypervolume"].append(float(hv(P)) if len(P) else 0.0)
        out["best"].append([float(v) for v in Fg.min(axis=0)])
    return out


def trial_rows(records, columns: list, sort_by: Optional[str] = None, descending: bool = False) -> list:
    """Rows {id, gen, **inputs, **outputs} of ``records`` sorted by ``sort_by`` (a column; missing
    values last), for the trial table. Raises ValueError naming an unknown column."""
    rows = [{"id": int(r["id"]), "gen": int(r["gen"]), **dict(r.get("inputs") or {}), **dict(r.get("outputs") or {})}
            for r in records]
    if sort_by is not None:
        if sort_by not in ("id", "gen") and sort_by not in columns:
            raise ValueError(f"sort column = {sort_by!r} is not a column; allowed: {['id', 'gen', *columns]}")
        have = [r for r in rows if r.get(sort_by) is not None]
        rest = [r for r in rows if r.get(sort_by) is None]
        rows = sorted(have, key=lambda r: r[sort_by], reverse=descending) + rest
    return rows

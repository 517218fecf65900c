"""Table 6.8 — FEA model sensitivity around FSCM474A (φj, Rt, lL), through the whole chain.

Each Table 6.7 design (φj 105 → 115°, Rt 3.6 → 3.1 mm, lL 42 → 40 %) is a new CCMDesign → CCM FE
(solvers.fe, four pure-moment cases) → CJ (solvers.fe.cj.cj_from_response) → the §6.4.2 wing (FSCM474A in
the LES at lL) → wing FE (solvers.wingfe) → tip objectives f1–f4 (eq. 4.5) → eq. 6.1. The seed's FEA
ran the LES alone (§6.4.2), so the rows compared with the seed do too; the full wing (DS + collar)
is reported beside them without a tolerance.

Two sets of rows (docs/decisions.md, "Wing FE readings (issue 15)"):
- "as printed": Table 6.8's numbers equal y(x_pert)/|Δx| (every printed rate × its deviation is
  within 36 % of the Table 6.4 base objective; a true rate would need every perturbation to double
  every objective), so ours is computed the same way, and compared within a factor 2 (examples._wingfe.factor2_rtol).
- "eq. 6.1": the derivative (y(x_pert) − y(x_opt))/|Δx|; the seed's is implied by Tables 6.8 and 6.4,
  printed − base/|Δx|, known only to the printed rounding u; tolerance 2u + 50 %. One implied rate
  (lL → downstroke sweep) contradicts the seed's own DSNM (Table 6.6) in sign: reported, not enforced.

quick=True: the CJs come from tests/wingfe_table68_fe_cjs.json (coarse CCM mesh, 5 load steps; the
command below regenerates it) and the wing FE runs 4 cycles at refine 1. quick=False computes the
CJs on the FE room's default mesh (10 steps) and runs 6 cycles at the default refine.
"""
from __future__ import annotations

TITLE = "Table 6.8 — wing FE sensitivity around FSCM474A (geometry → CCM FE → CJ → wing FE)"
REGENERATE = "python examples/63_table_6_8_fscm_sensitivity.py --regenerate-cache"
KEYS = ("phi_tip_deg", "theta_tip_deg", "x_tip_us_pct", "x_tip_ds_pct")
NAMES = ("bending", "twist", "upstroke sweep", "downstroke sweep")
UNITS = ("°", "°", "%", "%")
#: display units of the three parameters
PUNITS = {"phi_j_deg": "°", "rt_mm": "mm", "ll_pct": "cm"}
#: implied seed rates that the seed itself contradicts: reported, not enforced
CONFLICTS = {("ll_pct", "x_tip_ds_pct"): "the implied −0.36 %/cm (1.1 % → 0.73 % moving inboard) contradicts "
             "the DSNM's +0.53 %/cm for the same move (Table 6.6); ours keeps Table 6.6's sign"}


def _decimals(x: float) -> int:
    s = f"{x:g}"
    return len(s.split(".")[1]) if "." in s else 0


def _half_unit(x: float) -> float:
    return 0.5 * 10.0 ** (-_decimals(x))


def study(quick: bool = False, ds: str = "none"):
    """(SensitivityTable, cache) for the Table 6.7 designs; ds = "none" (LES alone) or "collar"."""
    from examples._wingfe import cj_cache, wing_objectives
    from solvers.wingfe import WingFEOptions
    from solvers.wingfe.sensitivity import fscm474a_table68
    cache = cj_cache(quick)
    opt, cycles = (WingFEOptions(refine=1, ds=ds), 4) if quick else (WingFEOptions(ds=ds), 6)
    return fscm474a_table68(cache, cycles=cycles, options=opt,
                            objectives_of=lambda lay, prm: wing_objectives(lay, cycles, opt)), cache


def rows(quick: bool = False) -> list[dict]:
    from examples._wingfe import factor2_rtol, row
    from solvers.wingfe.sensitivity import TABLE_6_4_FEA, TABLE_6_7, TABLE_6_8, cj_command
    tab, cache = study(quick, "none")
    fe = "coarse CCM mesh, 5 steps, cached" if quick else "CCM FE default mesh, 10 steps"
    out = []
    for p, r in zip(TABLE_6_7, tab.rows):
        seed = TABLE_6_8[p.name]
        cmd = (f"{cj_command({p.name: p.value})} ; workbench wingfe --preset fscm474a" if p.name != "ll_pct"
               else "workbench wingfe --preset fscm474a (CCM at lL 40 %)")
        printed = r.as_printed()
        u = PUNITS[p.name]
        for k, name, unit, s, base in zip(KEYS, NAMES, UNITS, seed, TABLE_6_4_FEA):
            o = printed[k]
            cause = ""
            if abs(o / s - 1) > 0.15:
                cause = ("y(x_pert)/|Δx| reading; our FSCM474A base objective differs from Table 6.4's "
                         f"({tab.base_objectives[k]:.3g} vs {base:g} {unit}, LES alone, {fe})")
            out.append(row("Table 6.8", f"{p.label}: {name} (as printed: y_pert/|Δx|)", s, o, f"{unit}/{u}", cmd,
                           cause, rtol=factor2_rtol(s, o)))
        for k, name, unit, s, base in zip(KEYS, NAMES, UNITS, seed, TABLE_6_4_FEA):
            dx = r.deviation
            implied = s - base / dx
            unc = _half_unit(s) + _half_unit(base) / dx
            o = r.rates[k]
            cause = ""
            if abs(o - implied) > 0.15 * abs(implied):
                cause = (f"seed implied by Tables 6.8 − 6.4/|Δx| = {implied:.3g} ± {unc:.2g} (printed rounding); "
                         f"a small difference of two nearby runs ({fe})")
            conflict = CONFLICTS.get((p.name, k))
            if conflict:
                out.append(row("Table 6.8", f"{p.label}: {name} (eq. 6.1 rate; seed implied)", round(implied, 4), o,
                               f"{unit}/{u}", cmd, conflict))
                continue
            out.append(row("Table 6.8", f"{p.label}: {name} (eq. 6.1 rate; seed implied)", round(implied, 4), o,
                           f"{unit}/{u}", cmd, cause, atol=2 * unc + 0.5 * abs(implied)))
    if not quick:  # the full wing (DS + LES–DS collar) for comparison, no seed counterpart
        tab2, _ = study(False, "collar")
        for p, r in zip(TABLE_6_7, tab2.rows):
            for k, name, unit, s in zip(KEYS, NAMES, UNITS, TABLE_6_8[p.name]):
                out.append(row("Table 6.8", f"{p.label}: {name} (eq. 6.1 rate, wing with DS + collar)", s,
                               r.rates[k], f"{unit}/{PUNITS[p.name]}", "workbench wingfe --preset fscm474a",
                               "the seed's FEA had no DS (§6.4.2); printed value is y_pert/|Δx|, not a rate"))
    return out


def regenerate_cache() -> None:
    """Recompute the committed CI cache of CJs (coarse mesh, 5 steps) through the CCM FE."""
    from examples._wingfe import CJ_CACHE, QUICK_FE
    from solvers.wingfe.sensitivity import CJCache, FSCM474A_DESIGN, TABLE_6_7
    cache = CJCache(None, QUICK_FE["mesh"], QUICK_FE["n_steps"])
    for prm in [dict(FSCM474A_DESIGN)] + [{**FSCM474A_DESIGN, p.name: p.value} for p in TABLE_6_7
                                          if p.name in FSCM474A_DESIGN]:
        cj = cache(prm)
        print(prm, "kφφ", round(cj.k_phiphi, 3), flush=True)
    cache.save(CJ_CACHE, regenerate=REGENERATE)
    print("wrote", CJ_CACHE)


if __name__ == "__main__":
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    if "--regenerate-cache" in sys.argv:
        regenerate_cache()
    else:
        from examples._wingfe import print_table
        print_table(rows(quick="--quick" in sys.argv))

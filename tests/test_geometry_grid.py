"""Acceptance: every design on a grid over the BTSCM and FSCM bounds that satisfies
eq. 2.5/5.3 builds a watertight single-body solid whose hinge is the only path from
root to tip, or is refused by the documented validity rule with its reason; the
refused fraction is printed and must be well under half. Designs outside the
bounds or constraints raise ValueError naming field, value and bound."""
import itertools
import os
import time

import numpy as np
import pytest

from geometry.ccm import BOUNDS_DEG_MM, CCMDesign, build_solid

RULE_REASONS = ("of the root face", "of the tip face", "cut the root face", "cut the tip face",
                "falls apart", "without the hinge")


def grid(kind, levels):
    lv = lambda key: np.linspace(*BOUNDS_DEG_MM[key], levels)  # noqa: E731
    ta = lv("theta_a") if kind == "fscm" else [None]
    for pc, pj, rc, rt, th in itertools.product(lv("phi_c"), lv("phi_j"), lv("rc"), lv("rt"), ta):
        yield pc, pj, rc, rt, th


def _check_one(args):
    """Build one grid design; return "built", "refused" or "outside" (asserting on the way)."""
    kind, pc, pj, rc, rt, th = args
    feasible = rc - rt / 2 >= 1.0 - 1e-9 and rc + rt / 2 <= 6.0 + 1e-9
    if not feasible:
        with pytest.raises(ValueError, match=r"rc - rt/2 = .* mm .*bound 1 mm"):
            CCMDesign.from_deg_mm(kind, pc, pj, rc, rt, theta_a_deg=th)
        return "outside"
    d = CCMDesign.from_deg_mm(kind, pc, pj, rc, rt, theta_a_deg=th)
    try:
        s = build_solid(d)
    except ValueError as e:
        assert "invalid CCM design" in str(e) and any(r in str(e) for r in RULE_REASONS), str(e)
        return "refused: " + ("end margin" if ("face" in str(e) and "within" in str(e)) or " cut the " in str(e)
                              else "one body" if "falls apart" in str(e) else "hinge path")
    assert s.watertight and s.bodies == 1 and s.volume_m3 > 0
    return "built"


def _check_chunk(chunk):
    return [_check_one(a) for a in chunk]


def sweep(kind, levels, workers=1):
    t0 = time.perf_counter()
    todo = [(kind, *g) for g in grid(kind, levels)]
    if workers > 1:
        import multiprocessing as mp
        chunks = [todo[i::workers * 8] for i in range(workers * 8)]
        with mp.get_context("fork").Pool(workers) as pool:
            res = [r for part in pool.map(_check_chunk, chunks) for r in part]
    else:
        res = _check_chunk(todo)
    built, outside = res.count("built"), res.count("outside")
    why = {k: res.count(k) for k in sorted(set(res)) if k.startswith("refused")}
    refused = sum(why.values())
    n = built + refused
    frac = refused / n
    print(f"\n{kind}: {levels}-level grid, {n} feasible designs ({outside} outside eq. 2.5/5.3 refused), "
          f"{built} built, {refused} refused by the validity rule = {100 * frac:.1f} % {why}, "
          f"{time.perf_counter() - t0:.0f} s with {workers} process(es)")
    return frac


@pytest.mark.parametrize("kind,levels", [("btscm", 4), ("fscm", 3)])
def test_coarse_grid_builds_or_is_refused_with_reason(kind, levels):
    # coarse grids put most angles on the bounds, where refusals gather
    assert sweep(kind, levels) < 0.5


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["btscm", "fscm"])
def test_seven_level_grid_builds_or_is_refused_with_reason(kind):
    assert sweep(kind, 7, workers=min(2, os.cpu_count() or 1)) < 0.25


@pytest.mark.parametrize("kind,key,bound,step", [
    ("btscm", "phi_c_deg", 35.0, -1e-6), ("btscm", "phi_j_deg", 145.0, 1e-6),
    ("fscm", "theta_a_deg", 90.0, -1e-6), ("fscm", "theta_a_deg", 180.0, 1e-6),
    ("btscm", "rc_mm", 2.5, -1e-6), ("fscm", "rt_mm", 2.5, -1e-6),
])
def test_just_outside_the_bounds_is_refused(kind, key, bound, step):
    a = dict(kind=kind, phi_c_deg=90.0, phi_j_deg=90.0, rc_mm=3.5, rt_mm=3.0,
             theta_a_deg=135.0 if kind == "fscm" else None)
    a[key] = bound + step
    field = key.rsplit("_", 1)[0]
    with pytest.raises(ValueError, match=rf"{field} = .* is outside the allowed range \[.*{bound:g}"):
        CCMDesign.from_deg_mm(**a)
    a[key] = bound  # the bound itself is allowed
    CCMDesign.from_deg_mm(**a)


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=25, deadline=None, derandomize=True)
@given(kind=st.sampled_from(["btscm", "fscm"]), pc=st.floats(35, 145), pj=st.floats(35, 145),
       rc=st.floats(2.5, 4.0), rt=st.floats(2.5, 4.0), th=st.floats(90, 180))
def test_random_designs_off_grid_build_or_are_refused(kind, pc, pj, rc, rt, th):
    r = _check_one((kind, pc, pj, rc, rt, th if kind == "fscm" else None))
    assert r in ("built", "outside") or r.startswith("refused: ")

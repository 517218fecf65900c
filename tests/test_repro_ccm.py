"""Reproduced CCM numbers of the dissertation (issue 15), asserted with tolerances.

The contact gap is the one parameter fitted (to Table 5.4's φsc of FSCM474A) and the end
taper the other (to the 7.4 g FSCM474A weighed); every other number here is predicted
(held out). Acceptance lines of issue 15 that our FE does not reach are strict xfails:
they state the seed number and fail loudly the day they start to hold.
FE tests run the examples' quick variant (coarse mesh, marked slow); the default-mesh
variants are the report's (benchmarks/reproduce.py), not a test.
"""
import importlib

import pytest


def ex(name):
    return importlib.import_module(f"examples.{name}")


def by_quantity(rows, text):
    hit = [r for r in rows if text in r["quantity"]]
    assert len(hit) == 1, (text, [r["quantity"] for r in rows])
    return hit[0]


# --- geometry (fast) ----------------------------------------------------------------

def test_fscm474a_mass_as_made_and_length():
    rows = ex("52_fscm474a_mass_length").rows(quick=True)
    m = by_quantity(rows, "mass as made")
    assert m["ours"] == pytest.approx(7.4, rel=0.10)
    fe = by_quantity(rows, "FE solid")
    assert 9.5 < fe["ours"] < 10.5                  # the §5.3 solid: no bores, no taper
    ln = by_quantity(rows, "length")
    assert ln["ours"] == pytest.approx(51.0, rel=0.10)


def test_table_2_2_normalisation():
    rows = ex("01_table_2_2_normalisation").rows(quick=True)
    assert by_quantity(rows, "κ5")["ours"] == pytest.approx(14.5, rel=0.01)
    assert by_quantity(rows, "κ4")["ours"] == pytest.approx(45.0, rel=0.01)


def test_rows_follow_the_contract():
    for name in ("01_table_2_2_normalisation", "52_fscm474a_mass_length"):
        mod = ex(name)
        assert isinstance(mod.TITLE, str) and mod.TITLE
        for r in mod.rows(quick=True):
            assert {"table", "quantity", "seed", "ours", "unit", "command", "cause"} <= set(r)
            if r["seed"] and abs(r["ours"] / r["seed"] - 1) > 0.15:
                assert r["cause"], r


# --- Chapter 2: ζUD, gap closure, stresses (coarse FE) ---------------------------------

@pytest.mark.slow
def test_zeta_ud_and_456a_gap_closes_in_downstroke():
    rows = ex("02_zeta_ud_gap_closure").rows(quick=True)
    z456 = by_quantity(rows, "ζUD BTSCM456A")["ours"]
    z354 = by_quantity(rows, "ζUD BTSCM354B")["ours"]
    assert z456 == pytest.approx(1.24, rel=0.15)
    assert z354 == pytest.approx(1.86, rel=0.15)
    assert by_quantity(rows, "gap closes")["ours"] == 1.0
    assert z354 > z456                                   # §2.6: 354B is the more flexible in upstroke


@pytest.mark.slow
def test_upstroke_peak_stress_fig_2_23_2_24():
    rows = ex("03_fig_2_23_2_24_peak_stress").rows(quick=True)
    assert by_quantity(rows, "BTSCM456A")["ours"] == pytest.approx(27.0, rel=0.15)
    assert by_quantity(rows, "BTSCM354B")["ours"] == pytest.approx(33.3, rel=0.15)


# --- Chapter 5: Table 5.4 (coarse FE) ----------------------------------------------------

@pytest.fixture(scope="module")
def t54():
    return {r["quantity"].split(" ")[0]: r["ours"] for r in ex("51_table_5_4_fscm474a_cj").rows(quick=True)}


@pytest.mark.slow
def test_table_5_4_contact_angle_and_coupling_ratios(t54):
    assert t54["φsc"] == pytest.approx(1.9, abs=0.3)             # the fitted row
    assert t54["θ/φ"] == pytest.approx(1.1 / 5.9, rel=0.25)      # held out
    assert t54["ψ/φ"] == pytest.approx(2.9 / 3.8, rel=0.15)      # held out
    assert t54["bilinear"] >= 0.98


@pytest.mark.slow
def test_table_5_4_contact_stiffens_the_upstroke(t54):
    """Contact is in the curve the CJ was fitted to: ka > 0 on the +φ (upstroke) side."""
    assert t54["φsc"] > 0 and t54["ka,φφ"] > 30.0


@pytest.mark.slow
def test_table_5_4_ka_acceptance(t54):
    """Issue 15 acceptance: ka,φφ in 90–180 % (seed 133 %) with contact in the fitted curve. The CJ
    ramps run to the yield stress (§3.6.2), so the post-contact slope is measured past the
    closure transient (main's ±0.635 N·m ramps saw only its start: 77 %)."""
    assert t54["φsc"] > 0                        # contact on the upstroke side, inside the fitted curve
    assert 90.0 <= t54["ka,φφ"] <= 180.0


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="issue 15 acceptance not reached: our FE of the SPEC geometry is "
                                       "1.4–2.1× stiffer than Table 5.4; no reading the text supports brings "
                                       "every entry within 20 % (decisions.md, 'CCM joint stiffness (issue 15)')")
def test_table_5_4_stiffness_acceptance(t54):
    for k, seed in (("kφφ", 7.4), ("kθθ", 5.9), ("kθφ", 1.1), ("kψψ", 3.8), ("kψφ", 2.9)):
        assert t54[k] == pytest.approx(seed, rel=0.20), k


# --- §5.5.1: the selection windows FSCM474A / FSCM145B were picked from --------------------

def test_table_5_4_cj_reproduces_the_set_a_window_of_section_5_5_1():
    """Held out, fast: the seed's own CJ of FSCM474A (Table 5.4, our SPEC §5 law and its Ks signs)
    under App. A.2's downstroke (−0.635 N·m bending, +0.1 N·m sweep, pre-contact) must give the
    forward sweep that put FSCM474A in Set A (§5.5.1: 2–2.5°; §5.6.1: "2° of forward sweep").
    With the coupling sign flipped the sweep would be +5.3° (backward)."""
    import math

    import numpy as np

    from geometry.joint import cj_preset
    q = np.linalg.solve(cj_preset("fscm474a").ks_nm_per_rad, np.array([-0.635, 0.0, 0.1]))
    assert q[0] < 0 and 2.0 <= -math.degrees(q[2]) <= 2.5


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="issue 15: our FSCM474A is stiffer than the dissertation's (the Table 5.4 "
                                       "gap seen from §5.5.1): downstroke forward sweep 1.6° (coarse) / 1.75° "
                                       "(default mesh) below Set A's 2–2.5° (decisions.md, 'CCM geometry against "
                                       "the text (issue 15, session 7)')")
def test_fscm474a_downstroke_sweep_in_set_a_window():
    rows = ex("50_table_5_3_designs").rows(quick=True)
    fwd = by_quantity(rows, "FSCM474A downstroke forward sweep")["ours"]
    assert 2.0 <= fwd <= 2.5

"""Reproduced DSNM numbers (issue 15): Table 4.8 against the dissertation, with the tolerance of the
issue (20 %, or 0.2° for f1/f2 and 0.3 % R for f3/f4); the rows the text cannot reach are pinned to
their measured, documented gap (docs/decisions.md "DSNM readings (issue 15)"), so a regression in
any room shows up as a number. The Exudyn "best settings" builder is checked against the Python one."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from geometry.wing import SPAR_MODULUS_NOMINAL_PA, SPAR_MODULUS_TUNED_PA, layout_preset
from solvers.dsnm import build_model, simulate

SEED = {"solid": (2.1, 0.40, 0.26, 0.14), "ga10-41": (2.2, 0.79, 0.77, 2.38),
        "ga20-15": (4.3, 0.29, 1.22, 2.07), "ga21-42": (5.4, 0.85, 1.46, 2.09)}
KEYS = ("phi_tip_deg", "theta_tip_deg", "x_tip_us_pct", "x_tip_ds_pct")
ATOL = (0.2, 0.2, 0.3, 0.3)


def _f(preset, **kw):
    ob = simulate(layout_preset(preset), cycles=None, **kw).objectives()
    return [ob[k] for k in KEYS]


def _within(seed, ours, atol):
    return abs(ours - seed) <= max(0.2 * abs(seed), atol)


def test_chapter_4_presets_carry_the_tuned_spar():
    """Table 3.4: the GA-tuned spar (Es 80 % of nominal) is what Chapter 4 runs; benchtop rigs stay nominal
    (Chapter 3 tunes from there). GA10-41 keeps Table 4.5's φsc 0.05°, Configurations 2–3 the fixed 2.4°."""
    for p in ("solid", "ga10-41", "ga20-15", "ga21-42", "configuration-1"):
        lay = layout_preset(p)
        assert lay.les.modulus_pa == pytest.approx(SPAR_MODULUS_TUNED_PA) == pytest.approx(0.8 * 134e9)
        assert lay.ds.modulus_pa == pytest.approx(SPAR_MODULUS_TUNED_PA)
    assert layout_preset("csa-40").les.modulus_pa == SPAR_MODULUS_NOMINAL_PA
    assert math.degrees(layout_preset("ga10-41").placements[0].cj.phi_sc_rad) == pytest.approx(0.05)
    assert all(math.degrees(p.cj.phi_sc_rad) == pytest.approx(2.4) for p in layout_preset("ga21-42").placements)


@pytest.mark.slow
def test_table_4_8_solid_every_objective():
    """The solid wing, a prediction from Chapter 3's values (no fit): every f1–f4 within tolerance;
    f1 itself within 5 % (2.11° against 2.1°)."""
    ours = _f("solid")
    for s, o, a, k in zip(SEED["solid"], ours, ATOL, KEYS):
        assert _within(s, o, a), (k, s, o)
    assert abs(ours[0] / 2.1 - 1) < 0.05
    # the nominal modulus misses f1 by 21 % (the reading this test pins)
    nominal = simulate(layout_preset("solid"), cycles=None, params={"Es": SPAR_MODULUS_NOMINAL_PA}).objectives()
    assert nominal["phi_tip_deg"] < 0.85 * 2.1


@pytest.mark.slow
def test_table_4_8_ga10_41():
    """GA10-41: f3, f4 within tolerance; f1 and f2 miss it by the documented gap (f1 +34 %, f2 −33 %),
    and the evidence for f1: the same wing with the CJ made rigid stays below the solid wing."""
    f1, f2, f3, f4 = _f("ga10-41")
    assert _within(0.77, f3, 0.3) and _within(2.38, f4, 0.3)
    assert 1.2 < f1 / 2.2 < 1.5 and 0.55 < f2 / 0.79 < 0.8
    lay = layout_preset("ga10-41")
    p0 = lay.placements[0]
    rigid = replace(lay, placements=(replace(p0, cj=replace(p0.cj, ks_nm_per_rad=100 * p0.cj.ks_nm_per_rad)),))
    r1 = simulate(rigid, cycles=None).objectives()["phi_tip_deg"]
    assert abs(r1 - 2.03) < 0.1 and r1 < _f("solid")[0]


@pytest.mark.slow
def test_table_4_8_ga20_15_and_ga21_42():
    """GA20-15: f2–f4 within tolerance, f1 +26 %. GA21-42: pinned to the measured miss (open, documented)."""
    f = _f("ga20-15")
    for s, o, a in list(zip(SEED["ga20-15"], f, ATOL))[1:]:
        assert _within(s, o, a), (s, o)
    assert 1.15 < f[0] / 4.3 < 1.4
    g = _f("ga21-42")
    assert np.allclose(g, (7.12, 1.70, 5.55, 12.6), rtol=0.25), g


def _scaled(lay, spar, **cj_kw):
    """The layout with every CJ on ``spar`` replaced by ``replace(cj, **cj_kw)``."""
    return replace(lay, placements=tuple(replace(p, cj=replace(p.cj, **cj_kw)) if p.spar == spar else p
                                         for p in lay.placements))


@pytest.mark.slow
def test_table_4_8_ga21_42_miss_follows_the_ds_cj_mass():
    """GA21-42 (docs/decisions.md "Table 4.8 misses"): the miss is carried by the DS CJ's 7 g on the
    2.1 g DS, not by its stiffness. With a 0.7 g DS CJ the wing is the LES-pair wing (f1 within
    tolerance, the DS CJ barely turns, being ~20× stiffer than the DS rod it replaces); f4 then rises
    steeply with that mass (1.4 → 1.8 → 12.6 % for 0.7, 3, 7 g)."""
    lay = layout_preset("ga21-42")
    light = simulate(_scaled(lay, "ds", mass_kg=0.0007), cycles=None)
    mid = simulate(_scaled(lay, "ds", mass_kg=0.003), cycles=None).objectives()
    f = light.objectives()
    assert np.allclose([f[k] for k in KEYS], (5.72, 0.32, 0.97, 1.39), rtol=0.15, atol=0.03), f
    assert _within(5.4, f["phi_tip_deg"], 0.2)
    d = [i for i, n in enumerate(light.spring_names) if "CJD1" in n][0]
    assert np.degrees(np.abs(light.q_rad[light.cycle_slice(-1), d]).max()) < 0.2
    assert f["x_tip_ds_pct"] < mid["x_tip_ds_pct"] < 2.5 < 0.25 * 12.6
    assert abs(mid["x_tip_ds_pct"] - 1.83) < 0.25


@pytest.mark.slow
def test_table_4_8_ga10_41_rates_against_table_6_6():
    """The evidence for GA10-41 f1 and f2: our backward differences (Table 6.5 steps: kφφ −10 %, kθθ
    −10 %, kθφ +10 %) against Table 6.6. ∂f1/∂kφφ is ~0.22 °/(N·m/rad) (seed 0.79), and the CJ share
    of f1 it implies (rate × kφφ / 0.9... ≈ 0.9°) equals the rigid-CJ difference; ∂f2/∂kθφ matches the
    seed's 0.17 while ∂f2/∂kθθ is ~4× below its 0.19."""
    lay = layout_preset("ga10-41")

    def scaled(i, j, fac):
        K = np.array(lay.placements[0].cj.ks_nm_per_rad)
        K[i, j] *= fac
        return simulate(_scaled(lay, "les", ks_nm_per_rad=K), cycles=None).objectives()

    base = simulate(lay, cycles=None).objectives()
    kpp, ktt, ktp = scaled(0, 0, 0.9), scaled(1, 1, 0.9), scaled(1, 0, 1.1)
    r_f1_kpp = (kpp["phi_tip_deg"] - base["phi_tip_deg"]) / 0.43
    r_f2_ktt = (ktt["theta_tip_deg"] - base["theta_tip_deg"]) / 0.54
    r_f2_ktp = (ktp["theta_tip_deg"] - base["theta_tip_deg"]) / 0.12
    assert 0.15 < r_f1_kpp < 0.3 and r_f1_kpp < 0.5 * 0.79
    share = r_f1_kpp * 0.43 / (1 / 0.9 - 1)         # the CJ share of f1 if it scales as 1/kφφ
    assert abs(share - (base["phi_tip_deg"] - 2.03)) < 0.2
    assert abs(r_f2_ktp - 0.17) < 0.06
    assert 0.02 < r_f2_ktt < 0.5 * 0.19


@pytest.mark.slow
def test_exudyn_native_builder_is_the_same_law():
    """Exudyn at its best settings (C++ torsional springs for the 3R joints, symbolic CJ law and driver)
    integrates the same model as the Python user functions: same tip to 1 µm at the same step, and
    within 0.1 mm of the DSNM over one cycle with the contact branch active."""
    pytest.importorskip("exudyn")
    from solvers.dsnm.exudyn_model import simulate_exudyn
    lay = layout_preset("csa-40")
    p0 = lay.placements[0]
    lay = replace(lay, placements=(replace(p0, cj=replace(p0.cj, phi_sc_rad=math.radians(-3.0))),))
    m = build_model(lay)
    T = 1 / m.frequency_hz
    tip = lay.les_reach_m
    t1, p1 = simulate_exudyn(m, T, step=4e-4, stations_m=[tip])
    t2, p2 = simulate_exudyn(m, T, step=4e-4, stations_m=[tip], native=True)
    assert np.max(np.abs(p1 - p2)) < 1e-6
    ref = simulate(m, cycles=1, rtol=1e-9, atol=1e-11)
    k = ref.cycle_slice(-1)
    from scipy.interpolate import interp1d
    tk = np.clip(ref.t_s[k], t2[0], t2[-1])
    e = np.max(np.linalg.norm(interp1d(t2, p2[:, 0], axis=0)(tk) - ref.markers([tip])[k, 0], axis=1))
    assert e < 1e-4
    with pytest.raises(ValueError, match="native"):
        simulate_exudyn(build_model(layout_preset("configuration-1")), T, native=True)


def test_pinned_collar_gives_the_printed_counts():
    """The 5-row collar (tested and rejected against Table 4.8, decisions.md) reproduces Table 3.2's
    13 links / 28 DOF for Configuration 1; the default sliding collar has one DOF more."""
    assert build_model(layout_preset("ga10-41"), collar="pinned").dof == 28
    assert build_model(layout_preset("ga10-41")).dof == 29
    with pytest.raises(ValueError, match="collar"):
        build_model(layout_preset("solid"), collar="welded")

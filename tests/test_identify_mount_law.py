"""Joint-law corrections of the mount joint (issue 16 item 3, session 10): once a mount compliance is in
the model, its law's symmetric and one-sided corrections are candidates, as the CCM's are."""
from __future__ import annotations

import math

import numpy as np
import pytest

from geometry.wing import layout_from_rig
from solvers.dsnm import build_model
from solvers.identify.cases import benchtop_rig
from solvers.identify.effects import REGISTRY
from solvers.identify.effects.structural import MOUNT_LAW_REF_RAD, mount_law_candidates
from solvers.identify.model import setup_for

LAWS = {e.name: e for e in mount_law_candidates()}


def _terms(effects, values):
    """The built model of the setup and its extra load terms (as simulate_cycle builds them)."""
    layout = layout_from_rig(benchtop_rig().to_dict())
    st = setup_for(layout, None, values, effects)
    model = build_model(st.layout, spar_flex=True)
    return model, [t(model, values) for t in st.terms]


def test_a_mount_law_acts_at_the_mount_joint_relative_to_its_stiffness():
    c = 1.0 / 30.0                                       # rad/(N·m): K = 30 N·m/rad
    law = LAWS["law@mount:phi:cubic"]
    model, terms = _terms([REGISTRY["clamp_compliance"], law],
                          {"clamp_compliance_rad_per_nm": c, "law@mount:phi:cubic.x": 0.5})
    (t,) = terms
    assert model.springs[t.spring].name == "clamp" and t.axis == 0
    q0 = MOUNT_LAW_REF_RAD
    zero = np.zeros(3)
    # x·K·q_ref·(q/q_ref)³: 0.5 × 30 × q_ref at q_ref, 8× that at 2 q_ref, odd
    assert t.law(np.array([q0, 0, 0]), zero) == pytest.approx(0.5 * 30.0 * q0, rel=1e-12)
    assert t.law(np.array([2 * q0, 0, 0]), zero) == pytest.approx(8 * 0.5 * 30.0 * q0, rel=1e-12)
    assert t.law(np.array([-q0, 0, 0]), zero) == pytest.approx(-0.5 * 30.0 * q0, rel=1e-12)


def test_a_one_sided_mount_law_acts_on_its_side_only():
    c = 0.02
    model, (t,) = _terms([REGISTRY["clamp_compliance"], LAWS["law@mount:phi:quad_neg"]],
                         {"clamp_compliance_rad_per_nm": c, "law@mount:phi:quad_neg.x": 1.0})
    q0, zero = MOUNT_LAW_REF_RAD, np.zeros(3)
    assert t.law(np.array([q0, 0, 0]), zero) == 0.0
    assert t.law(np.array([-q0, 0, 0]), zero) == pytest.approx(q0 / c, rel=1e-12)


def test_without_a_mount_joint_the_mount_law_adds_nothing_and_is_no_candidate():
    from solvers.identify.select import _available

    law = LAWS["law@mount:phi:cubic"]
    _model, terms = _terms([law], {"law@mount:phi:cubic.x": 0.5})
    assert terms == []
    assert not _available(law, ("aero_drag",)) and _available(law, ("aero_drag", "clamp_compliance"))
    # every mount law names the mount and its axis
    for e in LAWS.values():
        assert "mount" in e.place and e.requires and e.axis


def test_a_mount_law_is_screened_once_its_mount_is_accepted():
    """Search level (a linear stand-in): the truth is a mount (B) and its law (C); C is offered only
    after B is in the model, then found; with B left out of the candidates C is never tried."""
    from dataclasses import replace

    from tests.test_identify_select import LinearProblem, _samples, _shapes
    from solvers.identify.select import search

    s = _samples()
    sh = _shapes(s)
    sig = {"es": sh["es"], "eff_B": sh["B"], "eff_C": sh["C"]}

    def problem():
        p = LinearProblem(s, sig, s.mean_m - sh["B"] - sh["C"])
        p.effects["eff_C"] = replace(p.effects["eff_C"], requires=("eff_B",), kind="structural")
        return p

    res = search(problem(), structural=True, nonparametric=False)
    assert res.accepted == ("eff_B", "eff_C")
    res2 = search(problem(), candidates=["eff_C"], structural=True, nonparametric=False)
    assert res2.accepted == ()


def test_a_mount_law_changes_the_simulated_cycle_by_its_size():
    """In the compiled DSNM: a hardening mount law (x = 1, the correction equal to the linear torque at
    1°) moves the tip; the same law at x = 0 is the plain mount (bit-identical)."""
    from solvers.kinematics.cycles import FourierSeries

    layout = layout_from_rig(benchtop_rig().to_dict())
    drv = FourierSeries(4.0, np.array([math.radians(-8), 0.0]), np.array([0.0, math.radians(-28)]))
    tau = np.arange(64) / 64
    labels = [n for n, st in layout.markers if st > 0]

    def run(x):
        st = setup_for(layout, drv, {"clamp_compliance_rad_per_nm": 0.02, "law@mount:phi:cubic.x": x},
                       [REGISTRY["clamp_compliance"], LAWS["law@mount:phi:cubic"]])
        return st.simulate(tau, labels, cycles=3)

    plain, zero, hard = run(0.0), run(0.0), run(1.0)
    assert np.array_equal(plain, zero)
    tip = float(np.max(np.abs(hard - plain)))
    assert np.all(np.isfinite(hard)) and tip > 1e-4, tip       # > 0.1 mm somewhere on the cycle


def test_a_mount_joint_does_not_rename_the_spar_joints_so_a_3r_compliance_still_acts_on_its_joint():
    """Adding the mount joint must not shift the names of the 3R joints (they were numbered among all
    joints of the spar, so `3r-les-0` vanished and `3r-les-1` became another joint): the names are the
    same with and without it, and an added 3R compliance acts on the same (first inboard) joint."""
    layout = layout_from_rig(benchtop_rig().to_dict())
    plain = build_model(setup_for(layout, None, {}, []).layout, spar_flex=True)
    vals = {"clamp_compliance_rad_per_nm": 0.02}
    mounted = build_model(setup_for(layout, None, vals, [REGISTRY["clamp_compliance"]]).layout, spar_flex=True)
    names = lambda m: [s.name for s in m.springs if s.kind == "3r"]     # noqa: E731
    assert names(plain) == names(mounted) and "3r-les-0" in names(plain)
    st0 = {s.name: s.station_m for s in plain.springs}
    st1 = {s.name: s.station_m for s in mounted.springs}
    # the first 3R joint is still the innermost spar joint (the flexible spar starts after the mount)
    first = min((s for s in mounted.springs if s.kind == "3r"), key=lambda s: s.station_m)
    assert first.name == "3r-les-0" and st1["3r-les-0"] >= st0["3r-les-0"]

"""Localisation of residuals on arrays with known signatures (issue 8 item 1), and the effect registry."""
from __future__ import annotations

import math

import numpy as np
import pytest

from solvers.identify import REGISTRY, Effect, Parameter, localise, register_effect

LABELS = ("S100", "S250", "S330", "S420", "S500")
DIST = np.array([0.10, 0.25, 0.33, 0.42, 0.50])
PHASES = {"A": 0.0, "B": 0.27, "C": 0.5, "D": 0.77}
SIGMA = np.full((5, 3), 0.9e-3)


def _tau(n=4000, seed=0):
    return np.random.default_rng(seed).random(n)


def _noise_bias(tau, level=0.9e-3 * math.sqrt(51 / 4000), seed=1):
    """What a perfect model's bias against a 25-harmonic cycle mean looks like (its own noise)."""
    return level * np.random.default_rng(seed).standard_normal((tau.size, 5, 3))


def test_transition_signature_outboard_z():
    tau = _tau()
    bias = _noise_bias(tau)
    # outboard markers, z, bumps at both transitions (B, D), 3× the noise floor at the tip
    for ph in (PHASES["B"], PHASES["D"]):
        d = ((tau - ph + 0.5) % 1.0) - 0.5
        bump = np.exp(-0.5 * (d / 0.03) ** 2)
        for j in (3, 4):
            bias[:, j, 2] += 3.0 * 0.9e-3 * (DIST[j] / 0.5) * 2.2 * bump
    loc = localise(bias, tau, SIGMA, PHASES, LABELS, DIST)
    assert loc.significant
    assert loc.axis == "z"
    assert set(loc.markers) == {"S420", "S500"}
    assert set(loc.phases) == {"B", "D"}
    assert "outboard markers" in loc.summary and "both stroke transitions" in loc.summary
    assert 1.5 < loc.peak_ratio < 4.0
    assert "× the noise floor" in loc.summary


def test_midstroke_x_signature_and_whole_cycle():
    tau = _tau(seed=2)
    bias = _noise_bias(tau, seed=3)
    # x offset growing with span (camera yaw) through the whole cycle
    bias[:, :, 0] += 2e-3 * DIST / 0.5
    loc = localise(bias, tau, SIGMA, PHASES, LABELS, DIST)
    assert loc.axis == "x"
    assert set(loc.phases) == set("ABCD")
    assert "whole cycle" in loc.summary
    # mid-stroke only, y axis
    bias = _noise_bias(tau, seed=4)
    for ph in (PHASES["A"], PHASES["C"]):
        d = ((tau - ph + 0.5) % 1.0) - 0.5
        bias[:, :, 1] += 2e-3 * np.exp(-0.5 * (d / 0.04) ** 2)[:, None]
    loc = localise(bias, tau, SIGMA, PHASES, LABELS, DIST)
    assert loc.axis == "y" and set(loc.phases) == {"A", "C"}
    assert "mid-stroke" in loc.summary


def test_pure_noise_is_not_significant():
    tau = _tau(seed=5)
    loc = localise(_noise_bias(tau, seed=6), tau, SIGMA, PHASES, LABELS, DIST)
    assert not loc.significant
    assert loc.summary.startswith("no single phase window stands out")
    assert loc.overall_ratio < 0.2


def test_dropouts_are_ignored_not_counted():
    tau = _tau(seed=7)
    bias = _noise_bias(tau, seed=8)
    bias[:, 4, 2] += 3e-3
    clean = localise(bias, tau, SIGMA, PHASES, LABELS, DIST)
    holes = bias.copy()
    holes[np.random.default_rng(9).random(tau.size) < 0.05] = np.nan
    loc = localise(holes, tau, SIGMA, PHASES, LABELS, DIST)
    assert loc.markers == clean.markers == ("S500",)
    assert abs(loc.peak_ratio - clean.peak_ratio) / clean.peak_ratio < 0.05


def test_bad_input_named():
    tau = _tau(100)
    with pytest.raises(ValueError, match="sigma_m"):
        localise(np.zeros((100, 5, 3)), tau, np.zeros((5, 3)), PHASES, LABELS, DIST)
    with pytest.raises(ValueError, match="bias_m"):
        localise(np.zeros((99, 5, 3)), tau, SIGMA, PHASES, LABELS, DIST)


def test_registry_has_the_required_effects_with_complete_descriptions():
    # the spar's flexibility is not a candidate any more: a rig stating the spar has it in the baseline
    assert "spar_flexibility" not in REGISTRY
    required = {"aero_drag", "stiffness_nonlinearity", "contact_angle_offset",
                "mass_damping", "joint_friction", "clamp_compliance", "driver_lag", "camera_misalignment"}
    assert required <= set(REGISTRY)
    for e in REGISTRY.values():
        assert len(e.mechanism) > 40 and len(e.term) > 20 and len(e.signature) > 20
        for p in e.params:
            assert p.probe != 0.0
            assert p.lower <= p.absent + p.probe <= p.upper


def test_register_effect_extends_and_refuses_duplicates():
    e = Effect("test_marker_offset", "marker offset", "A marker sits off the spar axis by a constant amount.",
               "recorded markers shifted by a constant z offset", (Parameter("camera_pitch_rad", -1, 1, 0, probe=0.1, label="x", unit="rad"),),
               "constant offset", output=lambda m, v: m, needs_simulation=False)
    try:
        register_effect(e)
        assert "test_marker_offset" in REGISTRY
        with pytest.raises(ValueError, match="already registered"):
            register_effect(e)
    finally:
        REGISTRY.pop("test_marker_offset", None)
    with pytest.raises(ValueError, match="bounds"):
        Parameter("x", 1.0, 0.0)

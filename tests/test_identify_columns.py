"""Finite-difference runs of the diagnosis started from their anchor (issue 16, session 10).

A Jacobian column or a screening direction is a difference of two steady DSNM cycles. The run on
the far side starts from the anchor's end state (the near side, run to the full steady rule) and
stops on a relative steady test (:meth:`Problem.differencing`): its last two cycles differ by less
than ``COLUMN_STEADY_REL`` of its distance from the anchor's cycle. The claim tested: such a
difference equals the one a cold-started, fully steady run gives, to 3 % of its size — while a
run stopped after one cycle (what the relative test must not allow) misses it by far more.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from solvers.identify import select as sel
from solvers.identify.diagnosis import problem_for
from solvers.identify.select import FD_STEP, _scale
from solvers.kinematics import read_recording, read_rig

ROOT = Path(__file__).resolve().parents[1] / "sessions"


def _problem(**kw):
    return problem_for(read_recording(ROOT / "benchtop-ccm-recording.c3d"), read_rig(ROOT / "benchtop-ccm-rig.json"),
                       **kw)


def _rms(p, d):
    return float(np.sqrt(np.nanmean((d * p.w) ** 2)))


@pytest.fixture(scope="module")
def cold():
    """The CCM example's nominal values and, for ks and Es stepped by one FD step, cold-started
    (from rest) fully steady predictions: the reference differences."""
    p = _problem()
    p.warm_start = p.column_runs = False
    v0 = {s.name: s.absent for s in p.nominal_specs}
    f0 = p.predict(v0)
    out = {}
    for name in ("ks_nm_per_rad", "spar_es_rel"):
        spec = p.spec(name)
        v = dict(v0)
        v[name] = v0[name] + FD_STEP * _scale(spec)
        out[name] = (v, p.predict(v) - f0)
    return v0, out


def _column(v0, v, cycles=None, monkeypatch=None):
    p = _problem()
    if cycles is not None:
        monkeypatch.setattr(sel, "COLUMN_CYCLES", cycles)
    f0 = p.predict(v0)                         # the anchor: a full run (from rest)
    n0, c0 = p.n_column_runs, p.run_cycles
    with p.differencing(v0, ()):
        d = p.predict(v) - f0
    return p, d, p.n_column_runs - n0, p.run_cycles - c0


@pytest.mark.parametrize("name", ["ks_nm_per_rad", "spar_es_rel"])
def test_a_difference_run_from_its_anchor_equals_the_cold_steady_difference(cold, name):
    v0, ref = cold
    v, d_ref = ref[name]
    size = _rms(_problem(), d_ref)
    assert size > 1e-3                        # premise: a difference well above the integrator's floor
    p, d, n_col, cycles = _column(v0, v)
    assert n_col == 1 and cycles < 4           # a difference run, cheaper than a full warm run (≥ 4 cycles)
    assert _rms(p, d - d_ref) < 0.03 * size, (_rms(p, d - d_ref) / size, cycles)


def test_a_difference_run_stopped_after_one_cycle_misses_it(cold, monkeypatch):
    """The tolerance above discriminates: one cycle from the anchor leaves the transient in."""
    v0, ref = cold
    v, d_ref = ref["ks_nm_per_rad"]
    p, d, n_col, cycles = _column(v0, v, cycles=(1, 1), monkeypatch=monkeypatch)
    assert n_col == 1 and cycles == 1
    assert _rms(p, d - d_ref) > 0.03 * _rms(p, d_ref)


def test_difference_runs_are_cached_apart_from_residual_runs(cold):
    """A residual at the values of a difference run is a full run of its own (never the relaxed one)."""
    v0, ref = cold
    v, _ = ref["ks_nm_per_rad"]
    p, _d, _n, _c = _column(v0, v)
    n_ev, c0 = p.n_evaluations, p.run_cycles
    p.predict(v)
    assert p.n_evaluations == n_ev + 1 and p.run_cycles - c0 >= 4
    with p.differencing(v0, ()):
        p.predict(v)                           # the difference run is cached
    assert p.n_evaluations == n_ev + 1


def test_the_relative_steady_test_rejects_a_reference_of_the_wrong_shape():
    from geometry.wing import layout_from_rig
    from solvers.dsnm import simulate

    layout = layout_from_rig(read_rig(ROOT / "benchtop-ccm-rig.json").to_dict())
    with pytest.raises(ValueError, match="steady_ref_m must be a finite array of shape"):
        simulate(layout, cycles=1, steady_ref_m=np.zeros((3, 2, 3)), steady_rel=0.2)
    with pytest.raises(ValueError, match="steady_rel = 2.0 must be a number in"):
        simulate(layout, cycles=1, steady_rel=2.0)

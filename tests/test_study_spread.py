"""Spread rule (eq. B.10–B.16): hand-computed values and ZDT1 stopping before its budget."""
import numpy as np
import pytest

from solvers.optimize import parse_study, Study, read_archive
from solvers.optimize.spread import front_spread, spread_change, spread_converged
from solvers.insight import apof
from tests._study_util import zdt1_doc


def test_front_spread_by_hand():
    # a 2-objective front of 4 points; crowding of the interior two (normalised):
    F = np.array([[0.0, 1.0], [0.2, 0.6], [0.5, 0.3], [1.0, 0.0]])
    # d(1) = (0.5-0)/1 + (1-0.3)/1 = 1.2 ; d(2) = (1-0.2)/1 + (0.6-0)/1 = 1.4 → d_avg = std = 0.1
    s, ext = front_spread(F, None)
    assert ext.tolist() == [[0.0, 1.0], [1.0, 0.0]]
    assert s == pytest.approx((0 + 0.1) / (0 + 2 * 0.1))
    prev = np.array([[0.0, 1.3], [1.0, 0.0]])          # extreme 1 moved by 0.3
    s2, _ = front_spread(F, prev)
    assert s2 == pytest.approx((0.3 + 0.1) / (0.3 + 0.2))


def test_spread_change_weights_recent_changes_more():
    h = [1.0, 1.0, 1.0, 1.0, 2.0]
    # only the last step changes: i = 4 → 0.5^(5-4) |(2-1)/(1+1)| / 5 = 0.05
    assert spread_change(h, 5) == pytest.approx(0.05)
    h = [2.0, 1.0, 1.0, 1.0, 1.0]
    # first step: 0.5^(5-1) |(1-2)/3| / 5
    assert spread_change(h, 5) == pytest.approx(0.5 ** 4 / 3 / 5)
    assert spread_converged([0.5] * 5, 5, 1e-3)
    assert not spread_converged([0.5] * 4, 5, 1e-3)            # too few generations
    assert not spread_converged([0.5, 0.5, 0.5, 0.5, 0.6], 5, 1e-3)


def test_spread_rule_stops_zdt1_before_budget(tmp_path):
    doc = zdt1_doc(n_var=4, pop=24, gens=300, convergence={"stall_generations": 5, "spread_tolerance": 1e-3})
    spec = parse_study(doc)
    res = Study(spec, tmp_path / "z.archive.jsonl", workers=1).run()
    assert res.stop_reason == "spread"
    assert res.generations < 300
    # and it stopped near the analytic front f2 = 1 − √f1 (not by accident)
    F = np.array([r["F"] for r in apof(read_archive(tmp_path / "z.archive.jsonl").records)])
    gap = F[:, 1] - (1 - np.sqrt(F[:, 0]))
    assert np.median(gap) < 0.05
    assert F[:, 0].min() < 0.05 and F[:, 0].max() > 0.9

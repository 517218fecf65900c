"""Honest selection on a model with known signatures (issue 16 deliverable 4): the backward step.

A linear stand-in for the DSNM (predictions = a base + Σ parameter × signature) on real cycle
samples (a synthetic rigid-spar recording with 0.9 mm noise): the truth is B + C (two orthogonal
signatures), and candidate A's signature is B + C + D, D a shape not in the truth. A explains most
of the residual alone, so the forward step accepts A first; B and then C still pay with A in; once
both are in, A no longer pays on BIC and held-out χ² and must be dropped.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from geometry.wing import layout_from_rig
from solvers.identify import Effect, Parameter, Problem, samples_from_recording, search
from solvers.identify.cases import benchtop_rig
from solvers.identify.effects import SPAR_SPECS
from solvers.identify.synthetic import rigid_spar_cycle, synthesize

MARKERS = {"WR": 0.0, "S020": 0.02, "S100": 0.10, "S250": 0.25, "S330": 0.33, "S420": 0.42, "S500": 0.50}


def _samples(seed: int = 3):
    """Six noisy cycles (0.9 mm) of a rigid spar driven at −8° ± 28°, as cycle samples (WR, S020 the root)."""
    drv = lambda tau: math.radians(-8) - math.radians(28) * np.sin(2 * np.pi * np.asarray(tau))  # noqa: E731
    S = synthesize(rigid_spar_cycle(MARKERS, drv), list(MARKERS), drv, n_cycles=6, noise_m=0.9e-3, seed=seed)
    return samples_from_recording(S.recording, ("WR", "S020"), MARKERS, reference_length_m=0.5)


class LinearProblem(Problem):
    """Problem whose 'simulation' is pred = base + Σ_name value·signature[name] (no DSNM)."""

    def __init__(self, samples, signatures: dict, base: np.ndarray, **kw):
        rig = benchtop_rig(ccm=False)
        super().__init__(samples, layout_from_rig(rig.to_dict()), {"spar_es_rel": 1.0, "spar_beta_s": 0.001},
                         nominal_specs=SPAR_SPECS, spar_flex=True, **kw)
        self.sig = signatures
        self.base = base
        self.effects = {}
        for n in signatures:
            if n.startswith("eff_"):
                self.effects[n] = Effect(n, f"effect {n[4:]}", "a test mechanism " * 4, "a test term " * 3,
                                         (Parameter(n + ".p", -5.0, 5.0, 0.0, probe=1.0),), "a test signature " * 2,
                                         output=lambda m, v: m, place="here", axis="z")

    def _cycle(self, values, effects):
        pred = self.base + (values.get("spar_es_rel", 1.0) - 1.0) * self.sig["es"]
        for e in effects:
            pred = pred + values.get(e + ".p", 0.0) * self.sig[e]
        self.n_evaluations += 1
        grid = np.linspace(0, 1, 9)
        cs = CubicSpline(grid, np.zeros((9, pred.shape[1], 3)), axis=0, bc_type="periodic")
        return (cs, pred, None), []   # (spline, at the samples, the run's WingCycle: none here)


def test_first_accepted_effect_made_redundant_by_later_ones_is_dropped():
    s = _samples()
    d = s.distance_m[None, :] / 0.5
    tau = s.tau[:, None]

    def shape(axis, f):
        return _on_axis(s, axis, f)

    amp = 1.5e-3
    B = shape(2, amp * d * np.sin(2 * np.pi * tau))
    C = shape(2, amp * d * np.cos(4 * np.pi * tau))
    D = shape(0, amp * d * np.sin(6 * np.pi * tau))
    es = shape(1, 0.2 * amp * d * np.cos(2 * np.pi * tau))
    sig = {"es": es, "eff_A": B + C + D, "eff_B": B, "eff_C": C}
    p = LinearProblem(s, sig, s.mean_m - (B + C))
    res = search(p, structural=False)
    first = next(st.accepted for st in res.steps if st.accepted)
    assert first == "eff_A"                                     # A explains most alone: accepted first
    assert set(res.accepted) == {"eff_B", "eff_C"}, res.accepted  # ... and gone from the final model
    assert "eff_A" in res.dropped
    assert any("eff_A" in st.dropped for st in res.steps)
    assert res.final.values["eff_B.p"] == pytest.approx(1.0, abs=0.1)
    assert res.final.values["eff_C.p"] == pytest.approx(1.0, abs=0.1)
    # without the backward step the redundant effect stays
    p2 = LinearProblem(s, sig, s.mean_m - (B + C))
    res2 = search(p2, structural=False, backward=False)
    assert "eff_A" in res2.accepted


class _StallingProblem(LinearProblem):
    """As LinearProblem, but every model containing ``eff_stall`` fails the way a stalled or
    diverging DSNM run does (an exception from the simulation)."""

    def _cycle(self, values, effects):
        if "eff_stall" in effects and values.get("eff_stall.p", 0.0) != 0.0:
            try:
                raise RuntimeError("integrator step size underflow at t = 0.197 s (stalled)")
            except RuntimeError as exc:        # what Problem._cycle does with a failing simulation
                self.n_failed += 1
                self.last_failure = f"{type(exc).__name__}: {exc}"
                pred = np.full_like(self.base, 10.0)
                return (None, pred, None), []
        return super()._cycle(values, effects)


def test_a_candidate_whose_simulation_fails_is_named_and_the_search_goes_on():
    s = _samples()
    d = s.distance_m[None, :] / 0.5
    B = np.zeros_like(s.mean_m)
    B[:, :, 2] = 1.5e-3 * d * np.sin(2 * np.pi * s.tau[:, None])
    es = np.zeros_like(s.mean_m)
    es[:, :, 1] = 0.3e-3 * d * np.cos(2 * np.pi * s.tau[:, None])
    p = _StallingProblem(s, {"es": es, "eff_stall": B, "eff_B": B}, s.mean_m - B)
    res = search(p, structural=False)
    assert "eff_stall" in res.failed and "stalled" in res.failed["eff_stall"]
    assert res.accepted == ("eff_B",)


def _on_axis(s, axis: int, f) -> np.ndarray:
    """A marker field shaped like the samples' mean cycle (K, M, 3) [m]: ``f`` on ``axis``, zero elsewhere."""
    out = np.zeros_like(s.mean_m)
    out[:, :, axis] = f
    return out


def _shapes(s):
    d = s.distance_m[None, :] / 0.5
    out = {}
    for name, axis, f in (("B", 2, np.sin(2 * np.pi * s.tau[:, None])), ("C", 2, np.cos(4 * np.pi * s.tau[:, None])),
                          ("es", 1, 0.2 * np.cos(2 * np.pi * s.tau[:, None]))):
        a = np.zeros_like(s.mean_m)
        a[:, :, axis] = 1.5e-3 * d * f
        out[name] = a
    return out


def test_two_candidates_the_data_cannot_separate_are_reported_as_a_or_b():
    from solvers.identify import build_diagnosis

    s = _samples()
    sh = _shapes(s)
    twin = sh["B"] * (1.0 + 1e-4 * s.distance_m[None, :, None])      # the same signature to 1e-4
    p = LinearProblem(s, {"es": sh["es"], "eff_B": sh["B"], "eff_twin": twin}, s.mean_m - sh["B"])
    res = search(p, structural=False)
    assert len(res.accepted) == 1
    step = next(st for st in res.steps if st.accepted)
    other = ({"eff_B", "eff_twin"} - {step.accepted}).pop()
    assert step.ambiguous == (other,)
    d = build_diagnosis(p, res, 0.0)
    f = d.findings[0]
    assert " or " in f.title and f.ambiguous_with == [other]
    assert "would separate them" in f.separation and "another flapping frequency" in f.separation


def test_a_parameter_at_its_bound_gets_the_bound_widened():
    s = _samples()
    sh = _shapes(s)
    p = LinearProblem(s, {"es": sh["es"], "eff_B": sh["B"]}, s.mean_m - 8.0 * sh["B"])   # truth 8, bound 5
    res = search(p, structural=False)
    step = next(st for st in res.steps if st.accepted)
    assert "eff_B.p" in step.widened
    (lo0, hi0), (lo1, hi1) = step.widened["eff_B.p"]
    assert hi0 == 5.0 and hi1 > 8.0
    assert res.final.values["eff_B.p"] == pytest.approx(8.0, rel=0.05)


def test_nothing_named_explains_it_then_the_unnamed_term_is_fitted_and_reported_as_such(monkeypatch):
    """The wiring of deliverable 5 on the linear stand-in: a residual no candidate names (C) stays
    significant, so the search tries the unnamed regularised term where the localisation points (here
    a stand-in able to take the shape); it pays, it is reported as unnamed with its shape, and its
    roughness penalty is part of the fit's prior χ²."""
    import solvers.identify.effects.nonparametric as npm
    from solvers.identify import build_diagnosis

    s = _samples()
    sh = _shapes(s)
    calls = []

    def fake(problem, base, loc, **kw):
        calls.append((loc.axis, loc.markers))
        problem.sig["np@J:phi"] = sh["C"]
        return Effect("np@J:phi", "an unnamed generalised torque at the joint in flapping (about x)",
                      "Nothing in the library explains the residual; " * 2, "Tq = f(q) + … " * 3,
                      (Parameter("np@J:phi.p", -5.0, 5.0, 0.0, probe=1.0),), "where the localisation points",
                      output=lambda m, v: m, kind="nonparametric", place="the joint", axis="flapping (about x)",
                      penalty=lambda v: np.array([0.1 * v.get("np@J:phi.p", 0.0)]),
                      describe=lambda v: {"text": f"a torque of {v['np@J:phi.p']:.2f} units", "curve": {"q": [0, 1]}})

    monkeypatch.setattr(npm, "nonparametric_candidate", fake)
    p = LinearProblem(s, {"es": sh["es"], "eff_B": sh["B"]}, s.mean_m - sh["C"])
    res = search(p, structural=False)
    assert calls and calls[0][0] == "z"
    assert res.accepted == ("np@J:phi",)
    assert res.final.chi2_prior >= (0.1 * res.final.values["np@J:phi.p"]) ** 2 - 1e-9
    d = build_diagnosis(p, res, 0.0)
    assert d.findings[0].kind == "nonparametric" and "Unnamed" in d.note()
    assert "a torque of" in d.findings[0].evidence and d.overlay["nonparametric"]["np@J:phi"] == {"q": [0, 1]}
    # without the unnamed term the residual is left unexplained, and said so
    p2 = LinearProblem(s, {"es": sh["es"], "eff_B": sh["B"]}, s.mean_m - sh["C"])
    d2 = build_diagnosis(p2, search(p2, structural=False, nonparametric=False), 0.0)
    assert d2.findings == [] and "nothing in the library explains it" in d2.unexplained


class _SlowProblem(LinearProblem):
    """As LinearProblem, but every new 'simulation' checks the search's CPU budget first (as
    Problem._cycle does) and then burns 20 ms of CPU, like a slow DSNM run. As in Problem._cycle, a
    change of the output-only frame origin is no new simulation."""

    def _cycle(self, values, effects):
        from solvers.identify.select import ORIGIN_NAMES, BudgetExhausted

        key = (tuple(sorted((k, v) for k, v in values.items() if k not in ORIGIN_NAMES)), tuple(effects))
        seen = self.__dict__.setdefault("_seen", set())
        if key not in seen:
            if self.remaining_cpu_s() <= 0:
                raise BudgetExhausted("the CPU budget of the diagnosis is spent")
            import time

            c = time.process_time()
            while time.process_time() - c < 0.02:
                pass
            seen.add(key)
        return super()._cycle(values, effects)


def test_the_search_has_a_cpu_budget_and_says_where_it_stopped():
    """A cost bound on the whole search: with a budget that covers the re-tuning but not the search,
    it stops within the budget (+ one run) with the model accepted so far and says so; with a budget
    smaller than the re-tuning it refuses with a clear error; with none it finds B."""
    import time

    from solvers.identify import build_diagnosis
    from solvers.identify.select import BudgetExhausted

    s = _samples()
    sh = _shapes(s)
    sig = {"es": sh["es"], "eff_B": sh["B"], "eff_C": sh["C"]}
    p = _SlowProblem(s, sig, s.mean_m - sh["B"] - sh["C"])
    c0 = time.process_time()
    res = search(p, structural=False, cpu_budget_s=1.0)
    spent = time.process_time() - c0
    assert res.stopped and "CPU budget of 1 s ran out" in res.stopped
    assert spent < 1.0 + 0.5                      # the budget and the last (20 ms) run, plus bookkeeping
    assert set(res.accepted) == set(res.final.effects)
    assert p.cpu_deadline is None                 # the budget ends with the search
    d = build_diagnosis(p, res, spent)
    assert "Stopped early: the CPU budget" in d.note() and d.to_dict()["stopped"] == res.stopped
    with pytest.raises(BudgetExhausted, match="before the nominal parameters were re-tuned"):
        search(_SlowProblem(s, sig, s.mean_m - sh["B"]), structural=False, cpu_budget_s=0.05)
    with pytest.raises(ValueError, match="cpu_budget_s"):
        search(p, structural=False, cpu_budget_s=-1.0)
    full = search(_SlowProblem(s, sig, s.mean_m - sh["B"] - sh["C"]), structural=False)
    assert full.stopped is None and set(full.accepted) == {"eff_B", "eff_C"}


# -- the frame origin and the smallest effect of interest (issue 16, session 8) ---------------------------
def _rotation(s, base):
    """The change of ``base`` markers (n, M, 3) per radian of a camera yaw about z: (−y, x, 0)."""
    sig = np.zeros_like(base)
    sig[..., 0] = -base[..., 1]
    sig[..., 1] = base[..., 0]
    return sig


def _with_rotation(s, truth_rad: float, tolerance_rad: float, base=None, **kw):
    """A LinearProblem whose recording is the model (``base``, default the recording's cycle mean)
    turned by ``truth_rad`` about z, with a rotation candidate that declares ``tolerance_rad``."""
    sh = _shapes(s)
    base = s.mean_m if base is None else base
    model = base - truth_rad * _rotation(s, base)
    p = LinearProblem(s, {"es": sh["es"], "eff_rot": _rotation(s, base)}, model, **kw)
    p.effects["eff_rot"] = Effect("eff_rot", "a camera yaw", "the camera frame is turned about z " * 2,
                                  "markers turned by γ " * 3,
                                  (Parameter("eff_rot.p", -0.2, 0.2, 0.0, probe=1e-3, tolerance=tolerance_rad,
                                             label="γ", unit="rad", report_scale=180 / math.pi, report_unit="°"),),
                                  "x in proportion to span " * 2, output=lambda m, v: m, place="camera", axis="z")
    return p


def test_the_smallest_effect_rule_drops_a_rotation_inside_its_tolerance_and_keeps_a_larger_one():
    """A yaw of 0.035° pays on BIC and held-out χ² (it moves the tip marker 0.3 mm against 0.9 mm of
    noise over 6 cycles) but lies inside the declared 0.05° tolerance: not a finding, and said so; a
    yaw of 0.15° is one; with the rule off (statistics alone) the 0.035° yaw is accepted."""
    from solvers.identify import SmallestEffect, build_diagnosis

    s = _samples()
    tol = math.radians(0.05)
    small = search(_with_rotation(s, math.radians(0.035), tol), structural=False)
    assert small.accepted == ()
    assert "eff_rot" in small.below_interest and "tolerance" in small.below_interest["eff_rot"]
    alone = search(_with_rotation(s, math.radians(0.035), tol), structural=False, smallest_effect=None)
    assert alone.accepted == ("eff_rot",)
    assert math.degrees(alone.final.values["eff_rot.p"]) == pytest.approx(0.035, abs=0.012)
    p = _with_rotation(s, math.radians(0.035), tol)
    d = build_diagnosis(p, search(p, structural=False), 0.0)
    assert d.findings == [] and "Below the smallest effect of interest: a camera yaw pays" in d.note()
    assert "inside their declared tolerances" in d.note() and "no candidate above the smallest effect" in d.note()
    assert d.to_dict()["smallest_effect"]["noise_fraction"] == SmallestEffect().noise_fraction
    large = search(_with_rotation(s, math.radians(0.15), tol), structural=False)
    assert large.accepted == ("eff_rot",) and not large.below_interest
    # an override of the declared tolerance is honoured
    tight = search(_with_rotation(s, math.radians(0.035), tol), structural=False,
                   smallest_effect={"tolerances": {"eff_rot.p": math.radians(0.01)}})
    assert tight.accepted == ("eff_rot",)


def test_the_smallest_effect_rule_judges_what_an_effect_changes_against_the_scatter():
    """Without a tolerance, the rule compares the largest change an effect makes (one marker, axis and
    twentieth of the cycle, switched off in its fitted model) with the single-sample scatter: an
    effect moving the tip by ~0.6 σ is dropped under a declared 1.0 σ and kept under 0.3 σ."""
    from solvers.identify.select import effect_size

    s = _samples()
    sh = _shapes(s)
    amp = 0.6 * s.sigma_m[-1, 2] / 1.5e-3        # B peaks at 1.5 mm at the tip: scale it to 0.6 σ there
    sig = {"es": sh["es"], "eff_B": sh["B"]}
    res = search(LinearProblem(s, sig, s.mean_m - amp * sh["B"]), structural=False, smallest_effect=0.3)
    assert res.accepted == ("eff_B",)
    p = LinearProblem(s, sig, s.mean_m - amp * sh["B"])
    size, where = effect_size(p, res.final, "eff_B")
    assert size == pytest.approx(0.6, rel=0.2) and "S500 z" in where
    res1 = search(LinearProblem(s, sig, s.mean_m - amp * sh["B"]), structural=False, smallest_effect=1.0)
    assert res1.accepted == () and "below the declared 1×" in res1.below_interest["eff_B"]


def test_the_smallest_effect_option_rejects_bad_values_by_name():
    from solvers.identify import SmallestEffect

    s = _samples()
    for bad, msg in ((-0.1, "noise_fraction = -0.1"), (float("nan"), "noise_fraction = nan"),
                     ("big", "smallest_effect = 'big'"), ({"fraction": 1}, "unknown field"),
                     ({"tolerances": {"eff_rot.p": -1.0}}, "tolerances\\['eff_rot.p'\\] = -1.0")):
        with pytest.raises(ValueError, match=msg):
            search(_with_rotation(s, 0.0, 0.0), structural=False, smallest_effect=bad)
    with pytest.raises(ValueError, match="unknown parameter\\(s\\) \\['camera_roll'\\]"):
        search(_with_rotation(s, 0.0, 0.0), structural=False,
               smallest_effect=SmallestEffect(tolerances={"camera_roll": 0.001}))
    with pytest.raises(ValueError, match="tolerance = -1"):
        Parameter("x", 0.0, 1.0, 0.0, tolerance=-1)


def test_the_frame_origin_is_fitted_so_an_offset_root_marker_is_no_camera_rotation():
    """The recording's origin is the mean of one noisy marker; an error of it shifts every other
    marker alike. Made 3 standard errors of the root marker's mean here, it is absorbed by the
    origin nuisance (its prior: that mean and standard error) and no rotation is accepted; with the
    origin held exact, the rotation candidate (no tolerance, so statistics alone judge it) pays."""
    import dataclasses

    s0 = _samples()
    se = s0.origin_train_se_m
    c = 3.0 * float(se[0])
    y = s0.y_m.copy()
    y[..., 0] += c                                   # every spar marker: the origin is c off in x
    s = dataclasses.replace(s0, y_m=y, mean_m=s0.mean_m + np.array([c, 0.0, 0.0]))
    assert np.all(np.abs(s0.origin_train_m) < 4 * se)   # the prior the root marker gives
    fitted = search(_with_rotation(s, 0.0, 0.0, base=s0.mean_m), structural=False, smallest_effect=None)
    assert fitted.accepted == ()
    assert fitted.final.values["origin_dx"] == pytest.approx(c, abs=0.5 * c)
    held = search(_with_rotation(s, 0.0, 0.0, base=s0.mean_m, fit_origin=False), structural=False,
                  smallest_effect=None)
    assert held.accepted == ("eff_rot",)


def test_the_cli_flags_of_the_smallest_effect_become_the_rule_or_a_named_error():
    from solvers.identify import SmallestEffect
    from workbench.commands.diagnose import smallest_effect_arg

    assert smallest_effect_arg(None, []) == SmallestEffect()
    assert smallest_effect_arg("off", []) is None
    r = smallest_effect_arg("0.3", ["camera_yaw_rad=0.002"])
    assert r.noise_fraction == 0.3 and r.tolerances == {"camera_yaw_rad": 0.002}
    for frac, tol, msg in (("lots", [], "--smallest-effect 'lots'"), ("-1", [], "noise_fraction = -1"),
                           (None, ["camera_yaw_rad"], "--tolerance 'camera_yaw_rad'"),
                           (None, ["camera_yaw_rad=x"], "--tolerance 'camera_yaw_rad=x'"),
                           ("off", ["camera_yaw_rad=0.1"], "the rule is off")):
        with pytest.raises(ValueError, match=msg):
            smallest_effect_arg(frac, tol)


def test_a_structural_candidate_that_explains_clearly_more_wins_over_a_named_one(monkeypatch):
    """Named effects are screened first, but a structural candidate whose screen predicts more than
    CHALLENGE × the named winner's refitted gain is refitted in the same round and, with a BIC lower by
    more than CHALLENGE_MARGIN, is the round's winner (the top finding); without the challenge the named
    one is accepted first (session 11: the CCM's skewed hinge lost to a camera rotation that way)."""
    import solvers.identify.select as sel

    s = _samples()
    sh = _shapes(s)
    sig = {"es": sh["es"], "eff_N": sh["B"], "str_S": sh["B"] + sh["C"]}

    def problem():
        p = LinearProblem(s, sig, s.mean_m - sh["B"] - sh["C"])
        p.effects["str_S"] = Effect("str_S", "a structural test candidate", "a test mechanism " * 4,
                                    "a test term " * 3, (Parameter("str_S.p", -5.0, 5.0, 0.0, probe=1.0),),
                                    "a test signature " * 2, output=lambda m, v: m, place="there", axis="x",
                                    kind="structural")
        return p

    res = search(problem())
    assert next(st.accepted for st in res.steps if st.accepted) == "str_S"
    assert res.accepted == ("str_S",)
    monkeypatch.setattr(sel, "CHALLENGE", 0.0)
    res0 = search(problem())
    assert next(st.accepted for st in res0.steps if st.accepted) == "eff_N"


def test_a_cheap_model_refits_every_candidate_screening_near_the_best(monkeypatch):
    """On a model whose runs cost little (select.CHEAP_CYCLE_CPU_S), candidates beyond the n_refit best-screened
    are refitted when they screen within CHEAP_CLOSE of the best (the linearised screen can under-read a
    candidate that moves the re-tuned values); one far below is not; on a dear model only the n_refit best."""
    from solvers.identify import select

    s = _samples()
    d = s.distance_m[None, :] / 0.5
    tau = s.tau[:, None]

    def shape(axis, f):
        return _on_axis(s, axis, f)

    amp = 1.5e-3
    shapes = [shape(2, amp * d * np.sin(2 * np.pi * tau)), shape(2, amp * d * np.cos(4 * np.pi * tau)),
              shape(0, amp * d * np.sin(6 * np.pi * tau)), shape(0, amp * d * np.cos(2 * np.pi * tau)),
              shape(2, amp * d * np.sin(8 * np.pi * tau))]
    sizes = [1.0, 0.9, 0.8, 0.7, 0.1]               # screened gains ∝ size²: 1, .81, .64, .49 (≥ 1/4), .01
    sig = {"es": shape(1, 0.2 * amp * d * np.cos(2 * np.pi * tau))}
    truth = np.zeros_like(s.mean_m)
    for i, (sh, a) in enumerate(zip(shapes, sizes)):
        sig[f"eff_{i}"] = sh
        truth += a * sh

    def first_round(cheap: bool) -> set:
        monkeypatch.setattr(select, "CHEAP_CYCLE_CPU_S", 0.009 if cheap else -1.0)
        res = search(LinearProblem(s, sig, s.mean_m - truth), structural=False, max_effects=1)
        return set(res.steps[0].refits)

    assert select.CHEAP_CLOSE == 4.0 and select.CHEAP_EXTRA >= 2
    assert first_round(True) == {"eff_0", "eff_1", "eff_2", "eff_3"}
    assert first_round(False) == {"eff_0", "eff_1", "eff_2"}


def _twins_apart(s, sh, size_chi2: float):
    """Two candidates B + D and B − D around the truth B: D (fore-aft, along x, 3 cycles a stroke) scaled to
    ``size_chi2`` in χ² over the training cycles, so both fit B equally (their residual is D either way)."""
    d = s.distance_m[None, :] / 0.5
    D = np.zeros_like(s.mean_m)
    D[:, :, 0] = d * np.sin(6 * np.pi * s.tau[:, None])
    p0 = LinearProblem(s, {"es": sh["es"]}, s.mean_m)
    D *= math.sqrt(size_chi2 / float(np.sum(p0.weighted(s.mean_m + D, p0.train) ** 2)))
    return D


def test_two_candidates_whose_refits_the_held_out_noise_cannot_rank_are_a_or_b(monkeypatch):
    """B + D and B − D fit the truth B equally: what separates their χ² is the noise alone, 2‖2D/σ‖ on the
    held-out cycles (``heldout_z``), though their training BIC differ by more than the 6 of the BIC rule
    (this seed: the BIC rule alone reports one). A clear winner (B against B + 3D) is reported alone."""
    import solvers.identify.select as sel
    from solvers.identify import build_diagnosis

    s = _samples()
    sh = _shapes(s)
    D = _twins_apart(s, sh, 400.0)
    sig = {"es": sh["es"], "eff_plus": sh["B"] + D, "eff_minus": sh["B"] - D}
    p = LinearProblem(s, sig, s.mean_m - sh["B"])
    res = search(p, structural=False)
    step = next(st for st in res.steps if st.accepted)
    other = ({"eff_plus", "eff_minus"} - {step.accepted}).pop()
    a, b = step.refits[step.accepted], step.refits[other]
    assert b.bic - a.bic > 6.0                                   # the BIC rule alone would pick one …
    assert sel.heldout_z(p, a, b) < sel.AMBIGUITY_Z and b.stopped_early is None
    assert step.ambiguous == (other,)                            # … the held-out noise cannot rank them
    f = build_diagnosis(p, res, 0.0).findings[0]
    assert f.title == f"effect {step.accepted[4:]} or effect {other[4:]}" and f.ambiguous_with == [other]
    assert "would separate them" in f.separation and "rig frame" not in f.separation   # both act on the dynamics
    monkeypatch.setattr(sel, "AMBIGUITY_Z", 0.0)
    res0 = search(LinearProblem(s, sig, s.mean_m - sh["B"]), structural=False)
    assert next(st for st in res0.steps if st.accepted).ambiguous == ()
    monkeypatch.undo()
    # a clear winner: B against B + 3D (3D leaves 9 × 400 in χ², far beyond the noise of the difference)
    sig2 = {"es": sh["es"], "eff_B": sh["B"], "eff_off": sh["B"] + 3.0 * D}
    res2 = search(LinearProblem(s, sig2, s.mean_m - sh["B"]), structural=False)
    step2 = next(st for st in res2.steps if st.accepted)
    assert step2.accepted == "eff_B" and step2.ambiguous == ()
    assert sel.heldout_z(LinearProblem(s, sig2, s.mean_m - sh["B"]), step2.refits["eff_B"],
                         step2.refits["eff_off"]) > 5.0


def test_a_dead_band_whose_screen_underestimates_it_challenges_from_half_the_winners_gain(monkeypatch):
    """A structural candidate whose markers are nonlinear in its parameter — p·B + (p² − p)·C + (2p − p²)·F,
    so its shape at the probe (B + F) is not its shape at the truth p = 2 (2B + 2C) — screens at 2/3 of the
    named winner's gain (B alone) though its refit gains more; declared ``linear_screen=False`` it is refitted
    as a challenger from CHALLENGE_NONLINEAR × that gain and wins; declared linear (the default) it is never
    refitted in that round and the named one wins. (The rule is off by default, CHALLENGE_NONLINEAR = 0: on the
    blind suite it cost without gain; tested here at 0.5.)"""
    import solvers.identify.select as sel

    monkeypatch.setattr(sel, "CHALLENGE_NONLINEAR", 0.5)

    s = _samples()
    sh = _shapes(s)
    B, C = sh["B"], sh["C"]
    F = np.zeros_like(s.mean_m)
    F[:, :, 0] = s.distance_m[None, :] * np.sin(6 * np.pi * s.tau[:, None])
    p0 = LinearProblem(s, {"es": sh["es"]}, s.mean_m)
    size = {n: float(np.sum(sel._wcol(p0, a, p0.train) ** 2)) for n, a in (("B", B), ("C", C), ("F", F))}
    C = C * math.sqrt(0.05 * size["B"] / size["C"])       # the truth's part the named B lacks: 5 % of B's χ²
    F = F * math.sqrt(0.5 * size["B"] / size["F"])        # the probe's part the truth lacks

    class NonlinearProblem(LinearProblem):
        def _cycle(self, values, effects):
            (cs, pred, wing), out = super()._cycle(values, [e for e in effects if e != "str_NL"])
            if "str_NL" in effects:
                p = values.get("str_NL.p", 0.0)
                pred = pred + p * B + (p * p - p) * C + (2 * p - p * p) * F
            return (cs, pred, wing), out

    def run(linear: bool):
        p = NonlinearProblem(s, {"es": sh["es"], "eff_N": B}, s.mean_m - 2.0 * B - 2.0 * C)
        p.effects["str_NL"] = Effect("str_NL", "a structural test candidate", "a test mechanism " * 4,
                                     "a test term " * 3, (Parameter("str_NL.p", 0.0, 5.0, 0.0, probe=1.0),),
                                     "a test signature " * 2, output=lambda m, v: m, place="there", axis="x",
                                     kind="structural", linear_screen=linear)
        res = search(p, max_effects=1)
        return next(st for st in res.steps if st.accepted)

    st = run(False)
    named_gain = st.base.chi2_train - st.refits["eff_N"].chi2_train
    screened = next(c.predicted_dchi2 for c in st.screening if c.effect == "str_NL")
    assert sel.CHALLENGE_NONLINEAR * named_gain < screened < sel.CHALLENGE * named_gain   # only the dead-band rule
    assert st.accepted == "str_NL"
    assert st.refits["str_NL"].values["str_NL.p"] == pytest.approx(2.0, abs=0.05)
    assert st.refits["str_NL"].bic < st.refits["eff_N"].bic - sel.CHALLENGE_MARGIN
    assert run(True).accepted == "eff_N"
    monkeypatch.setattr(sel, "CHALLENGE_NONLINEAR", 0.0)          # off: the named one wins
    assert run(False).accepted == "eff_N"
    monkeypatch.setattr(sel, "CHALLENGE", 0.5)                    # … unless it screens above CHALLENGE × the gain
    assert run(False).accepted == "str_NL"

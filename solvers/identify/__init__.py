"""Identification: calibrate the model to a recording and find the physics it misses (SPEC §7, §10, §11).

One room (issue 16) replacing the former calibration and discrepancy rooms:

* entry points :func:`fit(recording, rig)` → :class:`Fit` (GA + polish on the cycle average, eq. 3.34)
  and :func:`diagnose(recording, rig)` → :class:`Diagnosis` (least squares + BIC on the cycle
  samples, held-out cycles, backward step) — the CLI and the app both call these;
* :class:`Parameter` — the one parameter type (an :class:`solvers.optimize.spec.Variable` with a
  nominal value, probe size, log search and report units);
* :class:`CycleRecording` — the one recording type: cycle samples (:class:`CycleSamples`) with a
  cycle-average view (:class:`solvers.kinematics.cycles.CycleAverage`);
* estimators: :func:`calibrate` / :func:`evaluate` (:mod:`.calibrate`, :mod:`.dsnm_model`) and
  :func:`search` / :func:`refit` / :func:`screen` (:mod:`.select`);
* :mod:`.effects` — the candidates, one module each (named ones in :data:`REGISTRY`; structural
  ones generated from the model); :mod:`.model` — how an effect enters the DSNM;
* :mod:`.synthetic`, :mod:`.cases` — synthetic recordings with known truth / concealed effects.
"""
from .params import Parameter
from .recording import CycleRecording, CycleSamples, samples_from_recording
from .calibrate import PHASE_SEGMENTS, FitReport, ModelCycle, calibrate, evaluate, rmse_eq334
from .dsnm_model import (DSNM_TUNABLE, calibrate_dsnm, corrected_driver, default_param_specs, dsnm_model,
                         simulate_cycle)
from .effects import REGISTRY, Effect, effect, register_effect
from .localise import Localisation, localise
from .select import FitResult, Problem, SearchResult, SmallestEffect, at_noise_floor, refit, screen, search
from .diagnosis import Diagnosis, Finding, build_diagnosis, problem_for
from .api import DISPLAY_UNITS, Fit, diagnose, fit

__all__ = ["Parameter", "CycleRecording", "CycleSamples", "samples_from_recording", "PHASE_SEGMENTS", "FitReport",
           "ModelCycle", "calibrate", "evaluate", "rmse_eq334", "DSNM_TUNABLE", "calibrate_dsnm", "corrected_driver",
           "default_param_specs", "dsnm_model", "simulate_cycle", "REGISTRY", "Effect", "effect", "register_effect",
           "Localisation", "localise", "FitResult", "Problem", "SearchResult", "at_noise_floor", "refit", "screen",
           "search", "SmallestEffect", "Diagnosis", "Finding", "build_diagnosis", "problem_for", "DISPLAY_UNITS", "Fit", "diagnose",
           "fit"]

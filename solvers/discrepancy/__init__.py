"""When model and recording disagree: locate the mismatch, name the missing physics, show the fit improve.

SPEC §11, issue 8. Public API:

* :func:`diagnose(recording, rig, *, candidates=None, progress=None) -> Diagnosis`
  — the whole pipeline on a kinematics ``Recording`` and a parsed ``rig/1`` ``Rig``.
* :class:`Diagnosis` (``note()``, ``to_dict()``, ``findings``, ``overlay``) and :class:`Finding`.
* :func:`localise(bias_m, tau, sigma_m, phase_tau, labels, distance_m) -> Localisation`
  — residual by marker × axis × phase vs the noise floor, with a one-line summary.
* :data:`REGISTRY`, :class:`Effect`, :class:`ParamSpec`, :func:`register_effect` —
  the candidate omitted effects; add one by registering it.
* :func:`samples_from_recording` → :class:`CycleSamples` (cycles, τ, noise floor, held-out split).
* :class:`Problem`, :func:`fit`, :func:`screen`, :func:`search` — the selection machinery.
* :mod:`.dsnm_terms` — every effect on the DSNM (load terms ``SparDragTerm``, ``MassDampingTerm``,
  ``CJTorqueTerm``; parameter, layout and driver changes; :class:`DSNMSetup`);
  :mod:`.synthetic` — DSNM recordings with concealed effects for tests and the benchmark.
"""
from .effects import REGISTRY, Effect, ParamSpec, register_effect, effect
from .localise import Localisation, localise
from .data import CycleSamples, samples_from_recording
from .search import Problem, fit, screen, search, FitResult, SearchResult
from .diagnosis import Diagnosis, Finding, diagnose, problem_for, build_diagnosis

__all__ = ["REGISTRY", "Effect", "ParamSpec", "register_effect", "effect", "Localisation", "localise",
           "CycleSamples", "samples_from_recording", "Problem", "fit", "screen", "search", "FitResult",
           "SearchResult", "Diagnosis", "Finding", "diagnose", "problem_for", "build_diagnosis"]

"""Dynamic Spar Numerical Model (DSNM), dissertation Ch. 3 / SPEC §5–6.

Public API::

    from solvers.dsnm import simulate, build_model, Trajectory
    traj = simulate(layout_preset("csa-40"), cycles=5)          # or cycles=None: steady-state rule
    traj.objectives()      # f1–f4 of eq. 4.5 (deg, % of half span)
    traj.markers([0.2, 0.5])   # (nt, 2, 3) spar-axis points, m
    model = build_model(layout, params={"Es_rel": 0.8, "beta_s": 6.8e-4, "ks": 1.7})
    model.add_term(my_drag)    # extra load law (see LoadTerm; solvers.dsnm.terms: the compiled ones)
    simulate(model, cycles=5)

Rigid links in absolute coordinates (r, Euler parameters, ṙ, ω′), constraint
set of eq. 3.6, Newton–Euler equations eq. 3.30 with Baumgarte stabilisation
eq. 3.21, CJ springs eq. 3.26–3.29 and 3R equivalent joints eq. 3.28.
"""
from .model import (DEFAULT_BETA_S, PARAMETER_NAMES, PRB_3R_COEFFS, PRB_3R_FRACTIONS, KernelTerms, LoadTerm, Model,
                    build_model, project_velocities)
from .simulate import DivergenceError, SimulationStalled, WallTimeExceeded, constraint_errors, make_rhs, phase_times, \
    simulate, spring_energy, steady_state_error
from .trajectory import Trajectory, relative_angles, rotation_matrices

__all__ = ["simulate", "build_model", "Model", "Trajectory", "LoadTerm", "KernelTerms", "PARAMETER_NAMES", "DEFAULT_BETA_S",
           "PRB_3R_FRACTIONS", "PRB_3R_COEFFS", "DivergenceError", "WallTimeExceeded", "SimulationStalled", "make_rhs",
           "constraint_errors", "spring_energy", "steady_state_error", "phase_times", "project_velocities", "relative_angles",
           "rotation_matrices"]

"""The DSNM one diagnosis run needs: nominal values and effects put into one setup (SPEC §11).

An effect enters the DSNM through its ``dsnm`` hook ``hook(setup, values)`` on a
:class:`DSNMSetup`: it adds a load term (a factory ``f(model) -> term``; the load
laws live with the DSNM's terms), edits the built model (``f(model)``, e.g. a
joint's stiffness about one axis), changes a DSNM parameter or the layout (a
compliant joint at the mount), or transforms the driver; an effect may instead
(or also) transform the simulated markers (camera frame). :func:`setup_for`
builds the setup, :meth:`DSNMSetup.simulate` runs
:func:`solvers.identify.dsnm_model.simulate_cycle` with it. Units SI; frames:
the DSNM's body frame (x forward, y along the spar at φD = 0, z down).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

# the DSNM's load laws (numpy reference + compiled form), one place to import them from
from solvers.dsnm.terms import (CJTorqueTerm, ContactLawTerm, DistributedForceTerm, JointLawTerm,  # noqa: F401
                                MassDampingTerm, SparDragTerm, ccm_spring_index, mount_placement)

__all__ = ["DSNMSetup", "setup_for", "DSNM_SIM", "WARM_CYCLES", "NOMINAL_TO_DSNM", "CJTorqueTerm",
           "MassDampingTerm", "SparDragTerm", "ContactLawTerm", "DistributedForceTerm", "JointLawTerm",
           "ccm_spring_index", "mount_placement"]

#: integration settings of every diagnosis run: LSODA with the compiled kernel is cheap enough
#: (~0.1 s CPU per steady cycle on the rigid benchtop) to integrate tightly, so finite-difference
#: sensitivities of 1e-3 relative steps are not drowned by step-size noise (rtol 1e-4 gives
#: ~0.06 mm jumps between neighbouring parameter values, as large as a Jacobian step's effect).
#: The steady-state tolerance sits at the integrator's own floor: at rtol 1e-6 consecutive cycles
#: of a steady run still differ by 0.05–2 µm (2 µm with the stiff clamp joint), so a tolerance of
#: 1 µm was met only by chance and such runs went on to ``max_cycles``.
#: ``cpu_time_s``: the cost bound of one run in process CPU seconds (with the DSNM's own bound on
#: integrator steps per cycle): a stalled or stiff candidate raises SimulationStalled, is reported by
#: name as not assessed and the search goes on — 120 s is ~35× a cold run of the CSA-40 benchtop on
#: its 3R model (3.5 s CPU). ``method`` "auto": the compiled BDF (no Python call per step; every load
#: term of solvers.dsnm.terms has its compiled form), LSODA for a model it cannot run. Measured on the
#: CSA-40 benchtop's 3R model (issue 16; benchmarks/discrepancy.py --speed repeats it): a warm run
#: costs 0.40 s CPU with the compiled BDF against 1.49 s with LSODA (6 cycles each), the markers
#: within 0.2 µm of a tight reference, and neighbouring parameter values differ as smoothly (third difference at 0.4 %
#: steps 0.3 µm against a first difference of 43 µm). atol 1e-10 (LSODA ran at 1e-8): the value an
#: earlier attempt found the BDF to need; it costs the same here (0.41 s at 1e-8).
DSNM_SIM = {"method": "auto", "rtol": 1e-6, "atol": 1e-10, "min_cycles": 4, "steady_tol_m": 3e-6,
            "samples_per_cycle": 200, "max_cycles": 40, "cpu_time_s": 120.0}

#: a warm-started run (:meth:`DSNMSetup.simulate` ``initial_state``) starts within ~0.1 mm of its
#: steady cycle; a 3R spar transient then still needs 4 cycles to fall to ~1 µm at the markers (the
#: cycle-to-cycle test on link centres alone stops too early); it stops after at most 6
WARM_CYCLES = (4, 6)

#: our nominal names (effects.NOMINAL_SPECS, SPAR_SPECS) → the DSNM's parameter: of the CCM
#: (placement 0), or of the spar
NOMINAL_TO_DSNM = {"ks_nm_per_rad": "cj0.ks", "ka_rel": "cj0.ka", "phi_sc_rad": "cj0.phi_sc",
                   "beta_c_s": "cj0.beta_c", "spar_es_rel": "Es_rel", "spar_beta_s": "beta_s"}


class _Factory:
    """An ``extra_terms`` factory for simulate_cycle: ``f(model, params) -> term``."""

    factory = True

    def __init__(self, fn: Callable):
        self.fn = fn

    def __call__(self, model, params):
        return self.fn(model)


@dataclass
class DSNMSetup:
    """What one DSNM run needs: layout, DSNM params (PARAMETER_NAMES, 'cj0.' = the CCM), spar_flex,
    extra load-term factories (``f(model) -> term``), model edits (``f(model) -> None``, applied to
    the built model before the run), the driver (FourierSeries, rad) and output transforms
    ``(markers (K, M, 3), values) -> markers``."""

    layout: object
    params: dict
    spar_flex: bool
    driver: object
    terms: list = field(default_factory=list)
    outputs: list = field(default_factory=list)
    edits: list = field(default_factory=list)
    beta_s: float = 0.0014
    final_state: np.ndarray | None = field(default=None, repr=False)   # set by simulate()
    cycle_links: np.ndarray | None = field(default=None, repr=False)   # set by simulate(): last cycle's link centres
    link_mass: np.ndarray | None = field(default=None, repr=False)     # set by simulate(): the links' masses (kg)
    info: dict = field(default_factory=dict, repr=False)               # set by simulate()
    #: ``f(setup)`` called after a run, updating what an edit reads from the run's own cycle (the pivot
    #: bearing's mount acceleration from the wing's momentum); when any is set, the run is repeated once
    #: from its end state and that second run is the result
    second_pass: list = field(default_factory=list, repr=False)

    def add_term(self, fn: Callable) -> None:
        self.terms.append(_Factory(fn))

    def add_edit(self, fn: Callable) -> None:
        self.edits.append(fn)

    def structure(self) -> tuple:
        """What fixes the DSNM's state layout (links): spar flexibility and the extra placements.
        Runs with the same structure can warm-start from each other (:meth:`simulate`)."""
        return (self.spar_flex, len(self.layout.placements))

    def simulate(self, tau: np.ndarray, labels: Sequence[str], *, initial_state: np.ndarray | None = None,
                 **sim_kw) -> np.ndarray:
        """Markers (len(tau), M, 3) [m] of the steady cycle relative to the wing root 'WR' at τ.

        initial_state: warm start (the ``final_state`` of a run with the same :meth:`structure`);
        the steady-state rule then needs only 2 cycles instead of ``min_cycles``. After the run
        ``self.final_state`` holds the end state and ``self.info`` the run's info."""
        from .dsnm_model import simulate_cycle

        kw = {**DSNM_SIM, **sim_kw}
        if initial_state is not None:
            kw["initial_state"] = initial_state
            kw["min_cycles"] = min(int(kw.get("min_cycles", WARM_CYCLES[0])), WARM_CYCLES[0])
            kw["max_cycles"] = min(int(kw.get("max_cycles", WARM_CYCLES[1])), WARM_CYCLES[1])
        roots = [n for n, st in self.layout.markers if st == 0.0]
        if not roots:
            raise ValueError("layout markers: one marker must sit at the wing root (station 0 m)")
        root = roots[0]
        cycles = 0
        for k in range(2 if self.second_pass else 1):
            if k == 1:                    # the edits now read the first run's cycle; go on from its end state
                for f in self.second_pass:
                    f(self)
                kw["initial_state"] = self.final_state
                kw["min_cycles"] = min(int(kw.get("min_cycles", WARM_CYCLES[0])), WARM_CYCLES[0])
                kw["max_cycles"] = min(int(kw.get("max_cycles", WARM_CYCLES[1])), WARM_CYCLES[1])
            labs, pos, info = simulate_cycle(self.layout, self.driver, tau, params=self.params,
                                             spar_flex=self.spar_flex, extra_terms=self.terms,
                                             model_edits=self.edits, labels=(root, *labels), **kw)
            cycles += int(info.get("cycles_run", 0))
            self.final_state = info.pop("final_state")
            self.cycle_links = info.pop("cycle_links_m")
            self.link_mass = info.pop("link_mass_kg")
        info["cycles_run"] = cycles
        self.info = info
        return pos[:, 1:] - pos[:, :1]


def setup_for(layout, driver, values: Mapping[str, float], effects: Sequence = (), *,
              beta_s: float = 0.0014, spar_flex: bool = True) -> DSNMSetup:
    """The DSNM setup for nominal ``values`` (our names, :data:`NOMINAL_TO_DSNM`) and ``effects``
    (:class:`~.effects.Effect` objects, applied in order through their ``dsnm`` hooks).
    spar_flex: the baseline has the spar's 3R joints (what a rig with a stated spar says)."""
    params = {"beta_s": float(beta_s)}
    for k, d in NOMINAL_TO_DSNM.items():
        if k in values:
            params[d] = float(values[k])
    st = DSNMSetup(layout, params, bool(spar_flex), driver, beta_s=float(params["beta_s"]))
    for e in effects:
        if e.dsnm is not None:
            e.dsnm(st, values)
        if e.output is not None:
            st.outputs.append(e.output)
    return st

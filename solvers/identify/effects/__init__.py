"""Candidate omitted effects (SPEC §11 item 2): one module each, holding its parameters and how it
changes the model (a :class:`~solvers.identify.model.DSNMSetup` hook and/or an output transform).

:mod:`.base` has the :class:`Effect` type and :data:`REGISTRY` of the named effects; importing this
package registers them (drag, mass damping, stiffness nonlinearity, contact offset, friction,
clamp, driver lag, camera, the pivot bearing). :mod:`.structural` generates candidates from a model's structure
(joints × axes, the mount, links, joint-law corrections) and :mod:`.nonparametric` the unnamed
generalised force. The spar's flexibility is not a candidate: a rig that states the spar's modulus
and diameter has the 3R joints in its baseline (SPEC §11).
"""
from .base import (CCM_SPECS, DEG, NOMINAL_SPECS, REGISTRY, RIG_KINDS, SPAR_ES, SPAR_SPECS, Effect, WingCycle, compound,
                   effect, register_effect)
from . import drag, mass_damping, stiffness, contact_offset, friction, clamp, driver_lag, camera, pivot  # noqa: F401  (register)

__all__ = ["Effect", "WingCycle", "REGISTRY", "register_effect", "effect", "compound", "NOMINAL_SPECS", "SPAR_SPECS", "SPAR_ES", "CCM_SPECS",
           "RIG_KINDS", "DEG"]

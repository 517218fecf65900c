"""DSNM load terms, one module a term (issue 16): each with its parameters, a numpy reference
evaluation (``term(t, r, A, v, w, q, qd) -> (F, T)``, the :class:`~solvers.dsnm.model.LoadTerm`
protocol) and its compiled form (``term.kernel_terms() -> KernelTerms``, evaluated in
``kernel._term_loads`` so the compiled integrator keeps running).

* :mod:`.drag` — :class:`SparDragTerm`, blade-element drag on the spar rod.
* :mod:`.mass_damping` — :class:`MassDampingTerm`, Rayleigh mass damping −α M u̇.
* :mod:`.joint_torque` — :class:`CJTorqueTerm`, c0 + c1 q + c3 q³ + Tf tanh(q̇/v0) at a CJ's bending angle.
* :mod:`.joint_law` — :class:`JointLawTerm` (polynomial / piecewise-linear, symmetric or one-sided,
  viscous / Coulomb / quadratic damping, on any axis of any spring joint) and
  :class:`ContactLawTerm` (φsc shift, contact stiffness, contact damping).
* :mod:`.distributed` — :class:`DistributedForceTerm`, per-direction forces linear and quadratic in
  the local velocity along links.
* :mod:`.mount` — :func:`clamp_placement` / :func:`mount_placement`, the compliant mount joint (a
  layout change whose springs the kernel already compiles).
"""
from .base import KernelTerms, ccm_spring_index, joint_torque_reference
from .distributed import DistributedForceTerm
from .drag import SparDragTerm
from .joint_law import ContactLawTerm, JointLawTerm
from .joint_torque import CJTorqueTerm
from .mass_damping import MassDampingTerm
from .mount import CLAMP_STATION_M, clamp_placement, mount_placement

__all__ = ["KernelTerms", "ccm_spring_index", "joint_torque_reference", "SparDragTerm", "MassDampingTerm",
           "CJTorqueTerm", "JointLawTerm", "ContactLawTerm", "DistributedForceTerm", "CLAMP_STATION_M",
           "clamp_placement", "mount_placement"]

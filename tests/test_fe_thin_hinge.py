"""A thin-hinge BTSCM of the 40 × 10 FE study (issue 17, session 8) runs to the full load.

Design 183 of that study (φc 93.29°, φj 101.01°, Rc 3.99 mm, Rt 2.5 mm, gap 0.38 mm, coarse
mesh, upstroke, 4 ramp increments) ended "ramp step did not converge at 95.6 % of the load":
one corner element of the hinge crushed (J → 0.25) because the Delrin law's bulk term in
Green–Lagrange strain is unstable in compression. With the volume barrier it must reach the
full load, and its tip rotation must not depend on the increments (the law is hyperelastic,
the moments conservative: 4 and 8 increments end at the same equilibrium, to the Newton
tolerance 1e-6·ref; stated tolerance 1e-3 relative, 1e-3° absolute).
"""
import math

import numpy as np
import pytest

from geometry.ccm import CCMDesign
from geometry.mesh import mesh_ccm
from solvers.fe.material import delrin
from solvers.fe.solver import FESolver, standard_cases

pytestmark = pytest.mark.slow
COARSE = dict(size_m=4e-3, hinge_size_m=2e-3, gap_size_m=2e-3)


def test_thin_hinge_design_reaches_the_full_load_independent_of_the_increments():
    d = CCMDesign.from_deg_mm("btscm", 93.29, 101.01, 3.99, 2.5, gap_mm=0.38)
    mesh = mesh_ccm(d, **COARSE)
    tips, minJ = [], []
    for n in (4, 8):
        s = FESolver(mesh, delrin())
        c = s.run(standard_cases(0.635, 0.1, n, which="upstroke")).cases["upstroke"]
        assert c.converged, c.status
        assert c.curve[-1, 0] == pytest.approx(0.635, rel=1e-12)   # the full ramp moment
        tips.append(np.degrees(c.tip_rad))
        u = c.displacement_m
        F = np.einsum("eai,eqaj->eqij", u[s.mesh.tets], s.dN) + np.eye(3)
        minJ.append(float(np.linalg.det(F).min()))
    assert tips[0][0] > 25.0                                        # a large-rotation design
    assert np.allclose(tips[0], tips[1], rtol=1e-3, atol=1e-3), tips
    assert min(minJ) > 0.5                                          # no crushed element

"""CJ extraction (solvers.fe.cj): exact recovery of a synthetic bilinear curve."""
import math

import numpy as np
import pytest

from solvers.fe.cj import BilinearFit, fit_bilinear


@pytest.mark.parametrize("k,ka,phi_sc", [(4.3, 3.93, math.radians(-5.0)), (7.4, 1.33, math.radians(1.9)),
                                         (1.7, 5.88, math.radians(-12.0))])
def test_synthetic_bilinear_curve_is_recovered_exactly(k, ka, phi_sc):
    truth = BilinearFit(k, ka, phi_sc, 1.0, 0.0)
    phi = np.linspace(-0.4, 0.4, 23)
    m = truth.moment(phi)
    fit = fit_bilinear(phi, m)
    assert fit.k_nm_per_rad == pytest.approx(k, rel=1e-9)
    assert fit.ka_rel == pytest.approx(ka, rel=1e-7)
    assert fit.phi_sc_rad == pytest.approx(phi_sc, rel=1e-7)
    assert fit.r2 == pytest.approx(1.0, abs=1e-12)


def test_noisy_curve_r2_drops_and_linear_curve_has_no_asymmetry():
    rng = np.random.default_rng(0)
    phi = np.linspace(-0.3, 0.3, 31)
    lin = fit_bilinear(phi, 2.0 * phi)
    assert abs(lin.ka_rel) < 1e-9 and lin.k_nm_per_rad == pytest.approx(2.0)
    noisy = fit_bilinear(phi, BilinearFit(2.0, 3.0, -0.1, 1, 0).moment(phi) + rng.normal(0, 0.05, phi.size))
    assert 0.8 < noisy.r2 < 0.999
    with pytest.raises(ValueError):
        fit_bilinear([0.1, float("nan"), 0.2, 0.3], [1, 2, 3, 4])

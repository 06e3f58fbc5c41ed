"""Lattice constants of REFERENCE section 2, to 4 digits."""

import pytest

from jaxmps.kernel import lattice_constants


@pytest.mark.parametrize("re, n0, lam, count, coef", [
    (2.1, 6.5397, 1.3884, 12, 0.44056),
    (3.1, 18.9764, 2.4485, 28, 0.08609),
    (4.0, 35.6092, 3.7071, 44, 0.03030),
])
def test_lattice_constants(re, n0, lam, count, coef):
    k = lattice_constants(re)
    # The table is given to 4-5 significant digits: compare at half a unit of the last digit.
    assert k.n0 == pytest.approx(n0, abs=5e-5)
    assert k.lambda0 == pytest.approx(lam, abs=5e-5)
    assert k.count == count
    assert k.lap_coef == pytest.approx(coef, abs=5e-6)

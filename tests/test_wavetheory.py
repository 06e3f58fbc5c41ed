"""Tests of jaxmps.wavetheory against the seed table (REFERENCE.md section 7) and identities."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jaxmps import wavetheory as wt

# The seed table in REFERENCE.md was computed with g = 9.81 (not the seed's 9.807).
SEED = dict(height=0.15, period=2.0, depth=0.64, g=9.81)
# Table values are quoted to 4-5 significant digits: rel 5e-4 is half a unit in the 4th digit.
REL = 5e-4


@pytest.fixture(scope="module")
def case() -> wt.WaveCase:
    return wt.describe(**SEED)


# (attribute, table value, tolerance). 4-5 digit entries: rel 5e-4. Entries quoted to 3
# significant digits (steepness 0.0335, return current -0.0193) get half a unit in their last
# digit as an absolute tolerance, since rel 5e-4 is tighter than the table itself.
SEED_TABLE = [
    ("k", 1.40519, None),
    ("L", 4.4714, None),
    ("kh", 0.8993, None),
    ("c", 2.2357, None),
    ("cg", 1.8022, None),
    ("biesel_piston", 0.88819, None),
    ("stroke_piston", 0.16888, None),
    ("madsen_x2", 1.903e-3, None),
    ("a2", 13.39e-3, None),
    ("crest", 0.0884, None),
    ("trough", -0.0616, None),
    ("ursell", 11.44, None),
    ("madsen_limit", 26.32, None),
    ("steepness", 0.0335, 5e-5),
    ("miche_limit", 0.1017, None),
    ("surface_orbital_velocity", 0.329, None),
    ("return_current", -0.0193, 5e-5),
]


@pytest.mark.parametrize("attr, expected, abs_tol", SEED_TABLE)
def test_seed_table(case: wt.WaveCase, attr: str, expected: float, abs_tol: float | None) -> None:
    value = getattr(case, attr)
    if abs_tol is None:
        assert value == pytest.approx(expected, rel=REL)
    else:
        assert value == pytest.approx(expected, abs=abs_tol)


def test_seed_ratio_and_beat_length(case: wt.WaveCase) -> None:
    # a2/a1 = 0.179 quoted to 3 digits: half a unit in the 3rd digit is rel 2.8e-3.
    assert case.a2 / case.a1 == pytest.approx(0.179, abs=5e-4)
    # 4.99 m quoted to 3 digits: abs 5e-3 m is half a unit in the last digit.
    assert wt.free_second_harmonic_beat_length(case) == pytest.approx(4.99, abs=5e-3)
    assert case.madsen_limit == pytest.approx(8 * math.pi**2 / 3, rel=1e-15)
    assert wt.madsen_ok(case)
    assert wt.validity(case) == []
    wt.check_breaking(case)  # the seed wave does not break


def test_default_g_is_seed_value() -> None:
    c = wt.describe(0.15, 2.0, 0.64)
    assert c.g == 9.807
    # g enters only through the dispersion relation: k differs slightly from the g = 9.81 table.
    assert c.k != wt.describe(**SEED).k


@pytest.mark.parametrize("kh_target", [0.01, 0.05, 0.3, 0.9, 2.0, 5.0, 20.0, 60.0])
def test_dispersion_residual(kh_target: float) -> None:
    # Build a period that gives the target kh, then check the solved k satisfies the relation.
    g, h = 9.807, 0.64
    k0 = kh_target / h
    period = 2 * math.pi / math.sqrt(g * k0 * math.tanh(k0 * h))
    k = wt.wavenumber(period, h, g=g)
    omega = 2 * math.pi / period
    # Newton converged to 1e-12 relative in k: residual relative to omega^2 well below 1e-10.
    assert abs(omega**2 - g * k * math.tanh(k * h)) / omega**2 < 1e-10
    assert k == pytest.approx(k0, rel=1e-10)


def test_wavenumber_rejects_bad_input() -> None:
    with pytest.raises(ValueError):
        wt.wavenumber(-1.0, 0.64)
    with pytest.raises(ValueError):
        wt.describe(0.1, 2.0, 0.0)


def test_piston_velocity_is_derivative(case: wt.WaveCase) -> None:
    t = np.linspace(0.0, 4.0, 41)
    dt = 1e-5
    for order in (1, 2):
        fd = (wt.piston_displacement(t + dt, case, order)
              - wt.piston_displacement(t - dt, case, order)) / (2 * dt)
        # Central difference error ~ (omega dt)^2 / 6 * |u|, far below 1e-8 m/s here.
        np.testing.assert_allclose(wt.piston_velocity(t, case, order), fd, atol=1e-8)


def test_piston_orders_differ_by_madsen_term(case: wt.WaveCase) -> None:
    """The signal's harmonics, by a discrete Fourier projection over one period, against the
    seed table: S0/2 at omega for both orders, Madsen's X2 = 1.903e-3 m at 2 omega only for
    order 2 (the table, not ``case.madsen_x2``, is the reference)."""
    n = 400
    t = case.period * np.arange(n) / n
    wt_ = case.omega * t
    for order, x2_expected in ((1, 0.0), (2, 1.903e-3)):
        x = wt.piston_displacement(t, case, order)
        # Over whole periods the sampled sines are orthogonal: projections are exact
        # up to rounding (1e-16 m).
        b1 = 2.0 / n * np.sum(x * np.sin(wt_))
        b2 = 2.0 / n * np.sum(x * np.sin(2 * wt_))
        a1 = 2.0 / n * np.sum(x * np.cos(wt_))
        a2 = 2.0 / n * np.sum(x * np.cos(2 * wt_))
        assert b1 == pytest.approx(0.16888 / 2, rel=REL)
        assert abs(a1) < 1e-15 and abs(a2) < 1e-15 and abs(np.mean(x)) < 1e-15
        assert b2 == pytest.approx(x2_expected, rel=REL, abs=1e-15)
        # Nothing above the second harmonic.
        resid = x - b1 * np.sin(wt_) - b2 * np.sin(2 * wt_)
        assert np.abs(resid).max() < 1e-15
    # 2-D t broadcasts.
    t2 = np.linspace(0.0, 2.0, 101)[:, None] * np.ones((1, 3))
    assert wt.piston_displacement(t2, case, 2).shape == t2.shape
    with pytest.raises(ValueError):
        wt.piston_displacement(t2, case, 3)


def test_paddle_velocity_in_phase_with_elevation(case: wt.WaveCase) -> None:
    t = np.linspace(0.0, case.period, 200, endpoint=False)
    u = wt.piston_velocity(t, case, 1)
    eta = wt.stokes2_elevation(0.0, t, case, 1)
    # Both are pure cos(omega t) with positive amplitude: correlation exactly 1 up to rounding.
    assert np.corrcoef(u, eta)[0, 1] == pytest.approx(1.0, abs=1e-12)


def test_biesel_limits() -> None:
    kh = np.array([1e-3, 1e-2, 3e-2])
    # Shallow: piston H/S -> kh, flap H/S -> kh/2, with O(kh^2) relative corrections.
    assert np.all(np.abs(wt.biesel_piston(kh) / kh - 1) < kh**2)
    assert np.all(np.abs(wt.biesel_flap(kh) / (kh / 2) - 1) < kh**2)
    # Deep: both -> 2 (flap correction ~ 2/kh).
    assert wt.biesel_piston(30.0) == pytest.approx(2.0, rel=1e-12)
    assert wt.biesel_flap(400.0) == pytest.approx(2.0, rel=1e-2)
    # Overflow-free forms equal the textbook expressions at moderate kh (rounding only).
    k = 0.8993
    textbook = 4 * math.sinh(k) ** 2 / (math.sinh(2 * k) + 2 * k)
    assert wt.biesel_piston(k) == pytest.approx(textbook, rel=1e-13)
    flap = (4 * math.sinh(k) / k) * (k * math.sinh(k) - math.cosh(k) + 1) / (
        math.sinh(2 * k) + 2 * k)
    assert wt.biesel_flap(k) == pytest.approx(flap, rel=1e-13)


def _wavemaker_height_over_stroke(kh: float, shape, n: int = 64) -> float:
    """Linear wavemaker theory (Dean & Dalrymple 1991, section 6.3) for a paddle whose
    horizontal displacement over the depth is (S/2) shape(s), s = (z + h)/h in [0, 1]:
    H/S = 4 sinh kh int_0^1 shape(s) kh cosh(kh s) ds / (sinh 2kh + 2kh), the integral by
    n-point Gauss-Legendre quadrature (exact to rounding for these smooth integrands)."""
    nodes, weights = np.polynomial.legendre.leggauss(n)
    s = 0.5 * (nodes + 1.0)
    integral = 0.5 * np.sum(weights * shape(s) * kh * np.cosh(kh * s))
    return 4.0 * math.sinh(kh) * integral / (math.sinh(2 * kh) + 2 * kh)


@pytest.mark.parametrize("kh", [0.05, 0.3, 0.8993, 2.0, 6.0])
def test_transfer_functions_against_quadrature(kh: float) -> None:
    # Piston: uniform displacement; flap hinged at the bed: displacement grows linearly
    # from the bed (0) to the still-water level (S/2).
    piston = _wavemaker_height_over_stroke(kh, lambda s: np.ones_like(s))
    flap = _wavemaker_height_over_stroke(kh, lambda s: s)
    assert wt.biesel_piston(kh) == pytest.approx(piston, rel=1e-12)
    assert wt.biesel_flap(kh) == pytest.approx(flap, rel=1e-12)


def test_flap_stroke(case: wt.WaveCase) -> None:
    # The flap stroke at SWL that makes the seed's H = 0.15 m, from the quadrature above.
    expected = case.height / _wavemaker_height_over_stroke(case.kh, lambda s: s)
    assert wt.flap_stroke(case) == pytest.approx(expected, rel=1e-12)
    # A flap moves less water at depth, so it needs a larger SWL stroke than a piston.
    assert wt.flap_stroke(case) > case.stroke_piston


def test_elevation_crest_trough(case: wt.WaveCase) -> None:
    x = np.linspace(0.0, case.L, 20001)
    eta = wt.stokes2_elevation(x, 0.0, case)
    # 20001 points per wavelength: grid max/min within (k dx)^2 a1 ~ 1e-9 m of the extrema.
    assert eta.max() == pytest.approx(case.crest, abs=1e-8)
    assert eta.min() == pytest.approx(case.trough, abs=1e-8)
    lin = wt.stokes2_elevation(x, 0.0, case, order=1)
    assert lin.max() == pytest.approx(case.a1, abs=1e-8)
    # Progressive in +x: eta(x, t) = eta(x - c t, 0).
    np.testing.assert_allclose(
        wt.stokes2_elevation(x, 0.3, case), wt.stokes2_elevation(x - case.c * 0.3, 0.0, case),
        atol=1e-12,
    )


def test_trough_with_secondary_crest() -> None:
    # Very shallow, steep-ish wave: a2 > a1/4, interior minimum formula applies.
    c = wt.describe(0.05, 6.0, 0.3)
    assert c.a2 > 0.25 * c.a1
    theta = np.linspace(0.0, 2 * math.pi, 200001)
    prof = c.a1 * np.cos(theta) + c.a2 * np.cos(2 * theta)
    assert prof.min() == pytest.approx(c.trough, abs=1e-9)  # fine grid, smooth interior min
    msgs = wt.validity(c)
    assert any("Stokes II" in m for m in msgs)
    assert any("Ursell" in m for m in msgs)
    assert not wt.madsen_ok(c)


def test_velocity_field(case: wt.WaveCase) -> None:
    u, w = wt.stokes2_velocity(0.0, 0.0, 0.0, case, order=1)
    # At SWL, theta = 0: u is the surface orbital amplitude, w = 0 (exact expressions).
    assert u == pytest.approx(case.surface_orbital_velocity, rel=1e-14)
    assert w == pytest.approx(0.0, abs=1e-15)
    # Bed: w = 0 for every x, t.
    x = np.linspace(0.0, case.L, 7)
    _, wb = wt.stokes2_velocity(x, -case.depth, 0.37, case)
    np.testing.assert_allclose(wb, 0.0, atol=1e-15)
    # Linear kinematic condition at SWL: d eta / dt = w(z = 0).
    t = np.linspace(0.0, 2.0, 11)
    dt = 1e-6
    deta = (wt.stokes2_elevation(0.5, t + dt, case, 1)
            - wt.stokes2_elevation(0.5, t - dt, case, 1)) / (2 * dt)
    _, w0 = wt.stokes2_velocity(0.5, 0.0, t, case, order=1)
    np.testing.assert_allclose(w0, deta, atol=1e-8)  # FD error ~ omega^2 dt^2 a1 omega
    # Second-order term amplitude at SWL, theta = 0.
    u2, _ = wt.stokes2_velocity(0.0, 0.0, 0.0, case, order=2)
    amp2 = 0.75 * (math.pi * case.height / case.L) ** 2 * case.c / math.sinh(case.kh) ** 4
    assert u2 - u == pytest.approx(amp2 * math.cosh(2 * case.kh), rel=1e-12)
    # Broadcasting of x, z, t.
    uu, ww = wt.stokes2_velocity(x[:, None], np.linspace(-0.64, 0, 5)[None, :], 0.0, case)
    assert uu.shape == ww.shape == (7, 5)


def test_breaking_raises_with_criterion() -> None:
    steep = wt.describe(0.5, 1.5, 2.0)  # deep-ish and steep: Miche
    assert steep.steepness >= steep.miche_limit
    with pytest.raises(ValueError, match="Miche"):
        wt.check_breaking(steep)
    assert any("Miche" in m for m in wt.validity(steep))
    tall = wt.describe(0.3, 20.0, 0.35)  # long wave, H/h = 0.86: McCowan
    assert tall.steepness < tall.miche_limit
    with pytest.raises(ValueError, match="McCowan"):
        wt.check_breaking(tall)
    assert any("McCowan" in m for m in wt.validity(tall))


def test_as_dict(case: wt.WaveCase) -> None:
    d = case.as_dict()
    assert d["k"] == case.k and d["madsen_x2"] == case.madsen_x2


def test_standing_wave_velocity_is_the_linear_mode():
    """The standing wave's initial velocity: divergence-free (central differences, 1e-6
    relative to a omega k), no flow through the bed and the walls, and w = d eta/dt =
    a omega cos(k x) at the still water level. Exact expressions: tolerances are round-off."""
    a, h, length = 0.03, 0.64, 2.24
    k = math.pi / length
    omega = math.sqrt(wt.G_SEED * k * math.tanh(k * h))
    x = np.linspace(0.05, length - 0.05, 9)[:, None]
    z = np.linspace(-h + 0.05, -0.05, 7)[None, :]
    e = 1e-5
    du = (wt.standing_wave_velocity(x + e, z, a, k, h)[0]
          - wt.standing_wave_velocity(x - e, z, a, k, h)[0]) / (2 * e)
    dw = (wt.standing_wave_velocity(x, z + e, a, k, h)[1]
          - wt.standing_wave_velocity(x, z - e, a, k, h)[1]) / (2 * e)
    assert np.max(np.abs(du + dw)) < 1e-6 * a * omega * k
    xs = np.linspace(0.0, length, 11)
    assert np.allclose(wt.standing_wave_velocity(xs, -h, a, k, h)[1], 0.0, atol=1e-15)
    assert np.allclose(wt.standing_wave_velocity(np.array([0.0, length]), -0.3, a, k, h)[0],
                       0.0, atol=1e-12)
    w_top = wt.standing_wave_velocity(xs, 0.0, a, k, h)[1]
    assert np.allclose(w_top, a * omega * np.cos(k * xs), rtol=1e-12, atol=1e-15)

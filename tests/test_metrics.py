"""Tests of jaxmps.metrics on synthetic signals with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jaxmps import metrics as mt

T = 1.3  # s, wave period of the synthetic signals
OMEGA = 2 * math.pi / T


def test_identical_series() -> None:
    t = np.linspace(0.0, 10.0, 1001)
    a = 0.07 * np.cos(OMEGA * t) + 0.01 * np.sin(2 * OMEGA * t)
    # Identical inputs: R = 1 up to rounding of the normalisation, RMSE exactly 0.
    assert mt.pearson_r(a, a) == pytest.approx(1.0, abs=1e-14)
    assert mt.rmse(a, a) == 0.0


def test_offset_and_scaling() -> None:
    t = np.linspace(0.0, 10.0, 1001)
    a = 0.07 * np.cos(OMEGA * t)
    # A constant offset d has RMSE |d| exactly (rounding only) and leaves R = 1.
    assert mt.rmse(a, a + 0.01) == pytest.approx(0.01, rel=1e-12)
    assert mt.pearson_r(a, a + 0.01) == pytest.approx(1.0, abs=1e-14)
    # Sign flip gives R = -1; constant input gives nan.
    assert mt.pearson_r(a, -2 * a) == pytest.approx(-1.0, abs=1e-14)
    assert math.isnan(mt.pearson_r(a, np.ones_like(a)))
    with pytest.raises(ValueError):
        mt.rmse(a, a[:-1])


def test_window_mask() -> None:
    t = np.arange(0.0, 1.0001, 0.1)
    m = mt.window_mask(t, 0.2, 0.5)
    np.testing.assert_array_equal(np.nonzero(m)[0], [2, 3, 4, 5])  # both ends inclusive
    with pytest.raises(ValueError):
        mt.window_mask(t, 0.5, 0.2)


@pytest.mark.parametrize("refine, dt", [(True, 1e-3), (False, 1e-4)])
def test_zero_down_crossing_heights_pure_cosine(refine: bool, dt: float) -> None:
    height = 0.15
    t = np.arange(0.0, 20 * T, dt)
    eta = 0.5 * height * np.cos(OMEGA * t + 0.3) + 0.02  # offset removed by remove_mean
    h = mt.zero_down_crossing_heights(t, eta, refine=refine)
    # 20 periods, the first and last partial waves dropped: 19 complete waves.
    assert h.size == 19
    # Fine sampling: raw sample extremes are within (omega dt)^2/4 ~ 6e-7 relative at dt = 1e-4;
    # the parabolic refinement leaves ~ (omega dt)^4 error at dt = 1e-3. Hence 1e-6 relative.
    np.testing.assert_allclose(h, height, rtol=1e-6)
    assert mt.mean_wave_height(t, eta, refine=refine) == pytest.approx(height, rel=1e-6)
    # Linearly interpolated crossings: period error ~ curvature * dt^2, well under 1e-6 s.
    assert mt.mean_wave_period(t, eta) == pytest.approx(T, abs=1e-6)


def test_zero_down_crossing_individual_waves() -> None:
    # Two waves of different heights, built period by period (each starts at a down-crossing).
    dt = 1e-3
    tau = np.arange(0.0, T, dt)
    wave = -np.sin(OMEGA * tau)  # starts at a zero down-crossing
    eta = np.concatenate([0.1 * wave, 0.2 * wave, 0.1 * wave, [0.0, -1e-3]])
    t = np.arange(eta.size) * dt
    h = mt.zero_down_crossing_heights(t, eta, remove_mean=False)
    # Parabolic refinement at dt = 1e-3: extremum error ~ (omega dt)^4, below 1e-9 m.
    np.testing.assert_allclose(h, [0.2, 0.4, 0.2], atol=1e-9)
    assert math.isnan(mt.mean_wave_height(t[:100], eta[:100]))  # no complete wave


def test_harmonic_fit_recovers_amplitudes_and_phases() -> None:
    t = np.arange(0.0, 7.3 * T, 0.01)  # non-integer number of periods on purpose
    a1, p1, a2, p2, mean = 0.075, 0.4, 0.0134, -1.1, 0.003
    eta = mean + a1 * np.cos(OMEGA * t - p1) + a2 * np.cos(2 * OMEGA * t - p2)
    fit = mt.harmonic_fit(t, eta, OMEGA, n_harmonics=3)
    # Noise-free data in the model span: least squares is exact to rounding (~1e-12).
    np.testing.assert_allclose(fit["amplitudes"], [a1, a2, 0.0], atol=1e-12)
    np.testing.assert_allclose(fit["phases"][:2], [p1, p2], atol=1e-10)
    assert fit["mean"] == pytest.approx(mean, abs=1e-12)
    z = fit["complex"]
    np.testing.assert_allclose(z[:2], [a1 * np.exp(-1j * p1), a2 * np.exp(-1j * p2)], atol=1e-12)
    assert fit["height_first"] == pytest.approx(2 * a1, rel=1e-10)
    # Height of the fitted periodic signal vs a dense direct evaluation (2048 pts/period: ~1e-6).
    th = np.linspace(0, 2 * math.pi, 200001)
    prof = a1 * np.cos(th - p1) + a2 * np.cos(2 * th - p2)
    assert fit["height"] == pytest.approx(prof.max() - prof.min(), rel=1e-5)
    assert fit["residual_rms"] < 1e-12


def _two_way_wave(
    t: np.ndarray, x: float, k: float, a_i: float, kr: float, phase: float
) -> np.ndarray:
    """Incident a_i cos(kx - wt + 0.2) plus reflected kr a_i cos(kx + wt + 0.2 + phase)."""
    inc = a_i * np.cos(k * x - OMEGA * t + 0.2)
    ref = kr * a_i * np.cos(k * x + OMEGA * t + 0.2 + phase)
    return inc + ref


def _k(depth: float = 0.64) -> float:
    from jaxmps.wavetheory import wavenumber

    return wavenumber(T, depth)


def test_reflection_two_gauge() -> None:
    k = _k()
    wavelength = 2 * math.pi / k
    t = np.arange(0.0, 10 * T, 0.005)
    x1, dx = 3.0, 0.25 * wavelength
    kr, ph = 0.2, 0.7
    e1 = _two_way_wave(t, x1, k, 0.05, kr, ph)
    e2 = _two_way_wave(t, x1 + dx, k, 0.05, kr, ph)
    res = mt.reflection_two_gauge(t, e1, e2, dx, k, OMEGA)
    # Exact linear synthetic data, integer periods: separation exact to rounding; 1e-3 per brief.
    assert res["Kr"] == pytest.approx(kr, abs=1e-3)
    assert res["a_incident"] == pytest.approx(0.05, rel=1e-3)
    assert res["a_reflected"] == pytest.approx(0.01, rel=1e-3)
    # Phase of B/A referred to gauge 1: B/A = kr exp(i (2 k x1 + 2 * 0.2 + ph)) by the convention.
    expected = np.angle(np.exp(1j * (2 * k * x1 + 0.4 + ph)))
    assert res["phase"] == pytest.approx(expected, abs=1e-6)
    # Pure incident wave: Kr = 0 (rounding only).
    e1i = _two_way_wave(t, x1, k, 0.05, 0.0, 0.0)
    e2i = _two_way_wave(t, x1 + dx, k, 0.05, 0.0, 0.0)
    assert mt.reflection_two_gauge(t, e1i, e2i, dx, k, OMEGA)["Kr"] < 1e-9
    with pytest.raises(ValueError):
        mt.reflection_two_gauge(t, e1, e2, 0.5 * wavelength, k, OMEGA)
    with pytest.warns(UserWarning):
        mt.reflection_two_gauge(t, e1, e2, 0.02 * wavelength, k, OMEGA)


def test_reflection_three_gauge() -> None:
    k = _k()
    wavelength = 2 * math.pi / k
    t = np.arange(0.0, 10 * T, 0.005)
    xs = np.array([4.0, 4.0 + 0.2 * wavelength, 4.0 + 0.55 * wavelength])
    kr, ph = 0.2, -1.3
    # A small bound second harmonic, which the fit separates from the fundamental.
    etas = np.stack([
        _two_way_wave(t, x, k, 0.05, kr, ph) + 0.004 * np.cos(2 * (k * x - OMEGA * t))
        for x in xs
    ])
    res = mt.reflection_three_gauge(t, etas, xs, k, OMEGA)
    # Exact model at the fundamental: least squares recovers it to rounding; 1e-3 per brief.
    assert res["Kr"] == pytest.approx(kr, abs=1e-3)
    assert res["a_incident"] == pytest.approx(0.05, rel=1e-3)
    assert res["residual"] < 1e-9  # consistent data: no misfit beyond rounding
    expected = np.angle(np.exp(1j * (0.4 + ph)))  # referred to x = 0
    assert res["phase"] == pytest.approx(expected, abs=1e-6)
    # Small noise: Kr still within 1e-3 (noise rms 1 mm vs a_i = 50 mm over ~2600 samples).
    rng = np.random.default_rng(0)
    noisy = etas + 1e-3 * rng.standard_normal(etas.shape)
    assert mt.reflection_three_gauge(t, noisy, xs, k, OMEGA)["Kr"] == pytest.approx(kr, abs=1e-3)
    with pytest.raises(ValueError):
        mt.reflection_three_gauge(t, etas[:2], xs[:2], k, OMEGA)


def test_gauge_scores() -> None:
    t = np.arange(0.0, 30.0, 0.002)
    ref = 0.075 * np.cos(OMEGA * t)
    sim = 0.9 * 0.075 * np.cos(OMEGA * t - 0.05)
    s = mt.gauge_scores(t, sim, ref, (5.0, 25.0))
    w = mt.window_mask(t, 5.0, 25.0)
    assert s["R"] == pytest.approx(mt.pearson_r(sim[w], ref[w]), rel=1e-15)
    assert s["RMSE"] == pytest.approx(mt.rmse(sim[w], ref[w]), rel=1e-15)
    # Heights from zero-down-crossings with parabolic refinement: 1e-6 relative (see above).
    assert s["height"] == pytest.approx(0.9 * 0.15, rel=1e-6)
    assert s["height_ref"] == pytest.approx(0.15, rel=1e-6)
    assert s["height_error"] == pytest.approx(-0.1, abs=1e-6)
    assert s["n_waves"] >= 14
    # R of two cosines with phase lag 0.05 rad over whole-ish periods: cos(0.05) to ~1e-3.
    assert s["R"] == pytest.approx(math.cos(0.05), abs=1e-3)


def test_incident_decay_fit_recovers_decay_and_reflection() -> None:
    """A decaying incident wave (mu = 0.03 1/m, k 1 % off the given one) plus a 5 % reflected
    wave, at 18 gauges whose first harmonics come from 12 s series with 1 mm noise per sample
    (7 % of the amplitude), as the linear-case experiment measures them: mu to 0.003 1/m (three
    grid steps of 0.001), the incident amplitude to 1 %, Kr to 0.01, k to 0.01 1/m."""
    rng = np.random.default_rng(3)
    omega, k_true, mu, a, kr = math.pi, 1.42, 0.03, 0.015, 0.05
    t = np.arange(0.0, 12.0, 0.02)
    xs = np.arange(1.0, 5.26, 0.25)
    z = []
    for x in xs:
        eta = (a * np.exp(-mu * x) * np.cos(k_true * x - omega * t)
               + kr * a * np.cos(k_true * x + omega * t + 0.7)
               + 0.001 * rng.standard_normal(t.size))
        z.append(mt.harmonic_fit(t, eta, omega, 1)["complex"][0])
    f = mt.incident_decay_fit(xs, np.array(z), 1.4055)
    assert abs(f["mu"] - mu) <= 0.003
    assert abs(f["a_incident"] / a - 1.0) <= 0.01
    assert abs(f["Kr"] - kr) <= 0.01
    assert abs(f["k"] - k_true) <= 0.01
    with pytest.raises(ValueError, match="G >= 5"):
        mt.incident_decay_fit(xs[:4], np.array(z[:4]), 1.4)

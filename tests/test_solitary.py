"""Solitary waves (jaxmps/solitary.py, wavemaker.signal = 'solitary'): the first-order theory,
Goring's (1978) piston path, the traced signal through the registry, the scene's checks, and a
coarse flume in which a wave of about the right height leaves the paddle."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from jaxmps import load_scene
from jaxmps.scene import SceneError
from jaxmps.simulate import Runner
from jaxmps.solitary import Solitary, celerity_third_order, crest, crests, pulse
from jaxmps.wavemaker import PADDLE_SIGNAL, make_paddle

G = 9.807


def _edge(wave: Solitary) -> float:
    return 1.0 / math.cosh(wave.theta_edge) ** 2


# --- theory -----------------------------------------------------------------------------------

@pytest.mark.parametrize("eps", [0.05, 0.1, 0.3, 0.6])
def test_the_wave_has_its_closed_form_decay_celerity_and_volume(eps):
    h = 0.3
    w = Solitary(eps * h, h, g=G)
    assert w.K == pytest.approx(math.sqrt(3 * eps * h / (4 * h**3)), rel=1e-14)
    assert w.c == pytest.approx(math.sqrt(G * h * (1 + eps)), rel=1e-14)
    x = np.linspace(-40.0 / w.K, 40.0 / w.K, 400001)
    t = 0.7
    eta = w.elevation(x, t)
    # Crest H at x = c t - lambda; volume 2 H / K (trapezoidal rule on 400k points: 1e-9).
    assert eta.max() == pytest.approx(w.height, rel=1e-8)
    assert x[np.argmax(eta)] == pytest.approx(w.c * t - w.lam, abs=2 * (x[1] - x[0]))
    assert np.trapezoid(eta, x) == pytest.approx(2 * w.height / w.K, rel=1e-9)
    assert w.volume == pytest.approx(2 * w.height / w.K, rel=1e-14)
    # The half-length is where eta = H / 100.
    assert float(w.elevation(w.c * t - w.lam + w.half_length, t)) == pytest.approx(
        0.01 * w.height, rel=1e-12)
    # u = c eta / (h + eta): largest at the crest, c H / (h + H).
    u = w.velocity(x, t)
    assert u.max() == pytest.approx(w.c * eps / (1 + eps), rel=1e-8) == w.u_max


def test_celerities_tend_to_the_long_wave_speed_and_agree_to_second_order():
    h = 0.5
    for eps in (1e-4, 1e-3):
        w = Solitary(eps * h, h, g=G)
        # c = sqrt(g h) (1 + eps / 2 + O(eps^2)), in both formulas.
        assert w.c / math.sqrt(G * h) - 1 == pytest.approx(eps / 2, rel=eps)
        assert w.c_third_order / math.sqrt(G * h) - 1 == pytest.approx(eps / 2, rel=eps)
    for eps in (0.1, 0.3):
        w = Solitary(eps * h, h, g=G)
        # sqrt(1 + e) against sqrt(1 + e - e^2/20 - 3 e^3/70): they differ by -e^2/40 + O(e^3).
        rel = w.c_third_order / w.c - 1
        assert rel < 0 and rel == pytest.approx(-eps**2 / 40, rel=0.5)
    assert celerity_third_order(0.15, 0.5, g=G) == pytest.approx(
        math.sqrt(G * 0.5 * (1 + 0.3 - 0.09 / 20 - 3 * 0.027 / 70)), rel=1e-14)


# --- Goring's piston --------------------------------------------------------------------------

@pytest.mark.parametrize("eps", [0.1, 0.3, 0.6])
def test_goring_path_starts_and_ends_at_rest_with_the_closed_form_stroke(eps):
    h = 0.5
    w = Solitary(eps * h, h, g=G)
    x0, u0 = w.paddle(np.asarray([-1.0, 0.0]))
    assert np.all(x0 == 0.0) and np.all(u0 == 0.0)
    x1, u1 = w.paddle(np.asarray([w.duration, w.duration + 3.0]))
    assert np.all(u1 == 0.0) and np.allclose(x1, w.stroke, rtol=0, atol=1e-15)
    # REFERENCE 16: stroke 2 H / (K h) = sqrt(16 H h / 3) for an endless generation; the finite
    # one (theta_b = 4.5, lowered by sech^2 theta_b) is short by 1 - tanh tb + tb sech^2 tb.
    tb = w.theta_edge
    assert w.stroke_infinite == pytest.approx(2 * w.height / (w.K * h), rel=1e-14)
    assert w.stroke / w.stroke_infinite == pytest.approx(
        math.tanh(tb) - tb * _edge(w), rel=1e-12)
    assert w.stroke / w.stroke_infinite - 1 == pytest.approx(-0.00247, abs=1e-5)
    # Goring's duration (2 / (K c)) (3.8 + H/h), with 3.8 -> theta_b and the same lowering.
    assert w.duration == pytest.approx(
        2 / (w.K * w.c) * (tb + eps * (math.tanh(tb) - tb * _edge(w))), rel=1e-12)
    # The crest leaves the paddle half-way through, at X = S / 2.
    assert w.crest_at_paddle == pytest.approx(w.duration / 2, rel=1e-12)
    xc, _ = w.paddle(np.asarray(w.crest_at_paddle))
    assert float(xc) == pytest.approx(w.stroke / 2, rel=1e-12)


def test_paddle_velocity_is_goring_law_at_the_paddle_and_solves_its_ode():
    h, eps = 0.4, 0.3
    w = Solitary(eps * h, h, g=G)
    t = np.linspace(0.0, w.duration, 3001)
    x, u = w.paddle(t)
    # dX/dt = c eta_b / (h + eta_b) with eta_b the theory's elevation at the paddle lowered by
    # its edge value H sech^2 theta_b (zero at both ends): to round-off.
    eta_b = w.elevation(x, t) - w.height * _edge(w)
    np.testing.assert_allclose(u, w.c * eta_b / (h + eta_b), rtol=0, atol=1e-13)
    # An independent integration of that ODE (RK45 at 1e-12) gives the same path.
    def rhs(tt, xx):
        e = w.elevation(xx, tt) - w.height * _edge(w)
        return w.c * e / (h + e)

    sol = solve_ivp(rhs, (0.0, w.duration), [0.0], t_eval=t, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(sol.y[0], x, rtol=0, atol=1e-9)
    # The velocity is the displacement's derivative (central differences, dt^2 error).
    np.testing.assert_allclose(np.gradient(x, t)[1:-1], u[1:-1], rtol=0,
                               atol=1e-4 * w.u_max)
    # Goring's original law (eta not lowered, start at theta = -theta_b): the same stroke
    # to within the lowering's 0.25 %.
    def rhs0(tt, xx):
        e = w.elevation(xx, tt)
        return w.c * e / (h + e)

    raw = solve_ivp(rhs0, (0.0, w.duration), [0.0], rtol=1e-12, atol=1e-14)
    assert raw.y[0, -1] == pytest.approx(w.stroke, rel=3e-3)
    assert raw.y[0, -1] == pytest.approx(w.stroke_infinite, rel=1e-3)


def test_newton_solves_the_implicit_relation():
    w = Solitary(0.15, 0.5, g=G)
    t = np.linspace(0.0, w.duration, 777)
    theta = w.paddle_phase(t)
    x, _ = w.paddle(t)
    np.testing.assert_allclose(theta, w.K * (w.c * t - x - w.lam), rtol=0, atol=1e-12)


# --- the traced signal ------------------------------------------------------------------------

SCENE = {"flume.depth": 0.2, "wave.height": 0.06, "flume.length": 2.0, "flume.height": 0.4,
         "particles.spacing": 0.02, "gauges.x": [0.3, 0.6], "time.dt": 0.0025,
         "time.duration": 1.8, "output.frame_interval": 0.0}


@pytest.fixture(scope="module")
def coarse_scene():
    """H/h = 0.3 on h = 0.2 m at l0 = 0.02 m (3 particles per H, 1,400 particles)."""
    return load_scene("solitary", SCENE)


def test_the_registered_signal_is_the_tabulated_path_and_scales_with_the_gain(coarse_scene):
    cfg = coarse_scene.compile()
    w = cfg.wave.solitary
    assert w.depth == pytest.approx(0.2) and w.height == 0.06  # at the simulated depth
    paddle = make_paddle(cfg.wave, cfg.wavemaker, cfg.time.dt)
    assert paddle.max_travel == pytest.approx(1.5 * w.stroke)
    fn = jax.jit(jax.vmap(lambda tt, g: PADDLE_SIGNAL["solitary"](paddle, tt, g), (0, None)))
    steps = np.arange(0, int(w.duration / cfg.time.dt) + 40)
    t = steps * cfg.time.dt  # the step's times: table nodes
    x, u = fn(jnp.asarray(t, jnp.float32), jnp.asarray(1.0, jnp.float32))
    x_ref, u_ref = w.paddle(t)
    # float32 round-off of X <= 0.25 m and of the node times.
    np.testing.assert_allclose(np.asarray(x), x_ref, rtol=0, atol=1e-6)
    np.testing.assert_allclose(np.asarray(u), u_ref, rtol=0, atol=1e-5)
    assert float(x[0]) == 0.0 and float(u[0]) == 0.0 and float(u[-1]) == 0.0
    # Between nodes: linear interpolation of a smooth path, error <= dt^2 max|X''| / 8.
    mid = (steps[:-1] + 0.5) * cfg.time.dt
    xm, _ = fn(jnp.asarray(mid, jnp.float32), jnp.asarray(1.0, jnp.float32))
    acc = np.max(np.abs(np.gradient(u_ref, t)))
    np.testing.assert_allclose(np.asarray(xm), w.paddle(mid)[0], rtol=0,
                               atol=cfg.time.dt**2 * acc / 8 + 1e-6)
    # The traced gain scales the stroke, and its derivative is the path at gain 1.
    g = jnp.asarray(0.8, jnp.float32)
    x8, u8 = fn(jnp.asarray(t, jnp.float32), g)
    np.testing.assert_allclose(np.asarray(x8), 0.8 * np.asarray(x), rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(np.asarray(u8), 0.8 * np.asarray(u), rtol=1e-6, atol=1e-7)
    dx = jax.grad(lambda gg: PADDLE_SIGNAL["solitary"](paddle, jnp.asarray(t[300],
                                                                     jnp.float32), gg)[0])(g)
    assert float(dx) == pytest.approx(float(x[300]), rel=1e-6)


def test_the_builtin_scene_loads_with_its_documented_wave():
    s = load_scene("solitary")
    assert s["wavemaker.signal"] == "solitary" and s["absorber.kind"] == "none"
    assert s["wave.height"] / s["flume.depth"] == pytest.approx(0.1)
    w = s.compile().wave.solitary
    assert w.stroke == pytest.approx(0.2185, abs=1e-4)  # the scene file's comment
    assert w.duration == pytest.approx(5.6, abs=0.01)
    assert not [m for m in s.warnings if "gauges.x" in m or "time.duration" in m]


# --- bad input --------------------------------------------------------------------------------

@pytest.mark.parametrize("over, match", [
    ({"wavemaker.kind": "flap"}, r"wavemaker.kind: 'flap' with wavemaker.signal = 'solitary'; "
                                 r"allowed: 'piston'"),
    ({"wavemaker.absorption": True}, r"wavemaker.absorption: true .* needs "
                                     r"wavemaker.absorption = false"),
    ({"wave.height": 0.2}, r"wave.height: 0.2 m gives H/h = 0.6667 on flume.depth = 0.3 m; "
                           r"allowed for a solitary wave: 0 < H/h <= 0.6 \(wave.height <= 0.18 m"),
    ({"flume.length": 3.0}, r"flume.length: 3.0 m is too short for the solitary wave .* allowed:"
                            r" flume.length >= 3.388 m"),
    ({"wavemaker.max_stroke": 0.2}, r"wavemaker.signal: the 'solitary' signal's stroke is "
                                    r"0.2185 m .* beyond wavemaker.max_stroke = 0.2 m"),
    ({"wavemaker.max_speed": 0.1}, r"the 'solitary' signal moves the paddle at 0.1635 m/s .* "
                                   r"beyond wavemaker.max_speed = 0.1 m/s"),
    ({"gauges.x": [0.1]}, r"gauges.x: 0.1 m is within the paddle's stroke \(its face reaches "
                          r"x = 0.219 m\); place gauges beyond it"),
])
def test_bad_solitary_scenes_are_refused_naming_key_value_and_limit(over, match):
    with pytest.raises(SceneError, match=match):
        load_scene("solitary", {"gauges.x": [2.0], **over})


def test_doubtful_gauges_are_warned():
    s = load_scene("solitary", {"gauges.x": [4.0], "time.duration": 2.0})
    assert any(m.startswith("gauges.x: 4.0 m is within") and "end wall" in m for m in s.warnings)
    assert any(m.startswith("time.duration: 2.0 s ends before the crest reaches the gauge at "
                            "x = 4.0 m") for m in s.warnings)
    # The default stroke limit (flume.depth) does not apply: H/h = 0.3 needs S = 1.26 h.
    s3 = load_scene("solitary", {"wave.height": 0.09, "flume.height": 0.6, "time.dt": 0.001})
    assert s3.compile().wave.solitary.stroke > s3["flume.depth"]


def test_crest_fit_finds_a_sampled_peak_between_samples():
    w = Solitary(0.03, 0.3, g=G)
    t = np.arange(0.0, 8.0, 0.02)
    xs = np.asarray([1.0, 2.0, 3.0])
    eta = w.elevation(xs[None, :], t[:, None])
    out = crests(w, xs, t, eta)
    for r in out["gauges"]:
        assert r["t_crest"] == pytest.approx(r["t_theory"], abs=1e-4)  # vs the 0.02 s sampling
        assert r["height_error"] == pytest.approx(0.0, abs=1e-4)
    # crest times within 1e-4 s over the 1.1 s between the outer gauges
    assert out["fit"]["celerity_error"] == pytest.approx(0.0, abs=2e-4)
    with pytest.raises(ValueError, match="the crest did not pass within the record"):
        crest(t[:100], eta[:100, 2])


def test_pulse_fit_times_a_noisy_record_where_the_crest_sample_jumps():
    """A sech^2 record with correlated noise of 2 % of H (a 0.03 s Gaussian filter of white
    noise, like a particle gauge's flat top): over 100 seeds the whole-pulse centre is within
    0.025 s of the theory's crest (measured: std 0.006 s, largest 0.018 s) while the crest's
    sample maximum scatters by 0.05 s (largest 0.135 s). On a clean record both are exact."""
    w = Solitary(0.03, 0.3, g=G)
    t = np.arange(0.0, 8.0, 0.01)
    x = 2.0
    t_true = float(w.crest_time(x))
    clean = w.elevation(x, t)
    tp, hp, rate = pulse(t, clean)
    assert tp == pytest.approx(t_true, abs=1e-6)
    assert hp == pytest.approx(w.height, rel=1e-6)
    assert rate == pytest.approx(w.K * w.c, rel=1e-6)  # eta(t) at fixed x: sech^2(K c (t - t_c))
    kernel = np.exp(-0.5 * (np.arange(-20, 21) * 0.01 / 0.03) ** 2)
    kernel /= np.sqrt(np.sum(kernel**2))
    err_p, err_c = [], []
    for seed in range(100):
        white = np.random.default_rng(seed).normal(size=t.size + 40)
        eta = clean + 0.02 * w.height * np.convolve(white, kernel, mode="valid")[: t.size]
        err_p.append(pulse(t, eta)[0] - t_true)
        err_c.append(crest(t, eta)[0] - t_true)
    err_p, err_c = np.abs(err_p), np.abs(err_c)
    assert err_p.max() < 0.025, err_p.max()
    assert np.std(err_p) < 0.25 * np.std(err_c), (np.std(err_p), np.std(err_c))
    with pytest.raises(ValueError, match="the pulse did not pass within the record"):
        cut = int(np.searchsorted(t, t_true)) + 5  # the record ends just past the crest
        pulse(t[:cut], clean[:cut])
    out = crests(w, [1.0, 2.0, 3.0], t, w.elevation(np.array([1.0, 2.0, 3.0])[None, :],
                                                    t[:, None]))
    assert out["fit_pulse"]["celerity_error"] == pytest.approx(0.0, abs=1e-5)


# --- a coarse flume ---------------------------------------------------------------------------

def test_a_solitary_wave_of_about_the_right_height_leaves_the_paddle(coarse_scene):
    runner = Runner(coarse_scene)
    res = runner.run()
    w = coarse_scene.compile().wave.solitary
    m = runner.model
    # The paddle ends where Goring's path puts it at the run's end (1.8 s: X(t), in motion).
    moved = (np.asarray(res.state.position)[m.moving_idx, 0]
             - m.particles.position[m.moving_idx, 0])
    np.testing.assert_allclose(moved, w.paddle(coarse_scene["time.duration"])[0], atol=1e-5)
    out = crests(w, coarse_scene["gauges.x"], res.gauge_t, res.gauge_eta)
    for r in out["gauges"]:
        # 3 particles per H at 1.5 and 3 depths from the paddle: the crest within 12 % of H
        # and on time within 3 % (measured: +3 % and -7 % of H, 0.0 and +1.7 % in time; the
        # coarse flume damps and slows the wave as it travels, -20 % of H by 5 depths).
        assert r["t_crest"] is not None, r
        assert abs(r["height_error"]) < 0.12, r
        assert r["t_crest"] == pytest.approx(r["t_theory"], rel=0.03), r
    # Nothing arrives before the wave: the record is still until its front (1 % of H) passes.
    t_front = float(w.crest_time(coarse_scene["gauges.x"][1])) - w.half_length / w.c
    early = res.gauge_t < t_front
    assert np.abs(res.gauge_eta[early, 1]).max() < 0.05 * w.height


def test_the_theory_drawn_and_scored_for_a_solitary_run_is_the_solitary_wave():
    """analysis.theory_elevation (the dashed curve of ``jaxmps plot``) is the first-order
    solitary wave of the scene, not the regular design wave's Stokes theory."""
    from jaxmps.analysis import theory_elevation

    s = load_scene("solitary")
    wave = s.compile().wave.solitary
    t = np.linspace(0.0, 5.0, 501)
    eta = theory_elevation(s, 1.8, t)
    np.testing.assert_allclose(eta, wave.elevation(1.8, t), rtol=0, atol=1e-15)
    assert eta.max() == pytest.approx(wave.height, rel=1e-3)
    assert t[np.argmax(eta)] == pytest.approx(float(wave.crest_time(1.8)), abs=0.01)

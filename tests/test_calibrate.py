"""Calibration: the estimators (jaxmps.estimators), the one optimisation loop
(jaxmps.optimize: log space, stop rules, step halving, the overflow retry), the problems
(jaxmps.calibrate, on a fake flume), a real rollout overflow, and the command line's bad input
(exit 2, one line, no file)."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import optax
import pytest

from jaxmps import load_scene
from jaxmps.calibrate import calibrate
from jaxmps.cli import main
from jaxmps.estimators import harmonic_height, height_window, incident_height, wave_height
from jaxmps.rollout import RolloutOverflowError, make_rollout
from jaxmps.state import Params


def test_wave_height_of_a_sampled_cosine_is_exact():
    # 50 samples per period hit the crest (phase 0) and the trough (phase pi) exactly.
    t = np.arange(400) * 0.02
    eta = 0.03 * np.cos(2 * np.pi * t / 1.0) + 0.004 * np.cos(4 * np.pi * t / 1.0)
    h = float(wave_height(jnp.asarray(eta), 100, 50, 4))
    assert h == pytest.approx(0.06, rel=1e-6)


def test_harmonic_height_of_a_stokes_series_is_crest_to_trough_and_ignores_a_spike():
    # eta = a1 cos + a2 cos 2 (bound, in phase) + mean: crest - trough = 2 a1 exactly, and
    # over whole periods the mean and the second harmonic drop out of the fit.
    per, periods, first = 50, 4, 7
    k = jnp.arange(first + per * periods + 5)
    theta = 2 * jnp.pi * (k - first) / per + 0.3
    eta = 0.03 * jnp.cos(theta) + 0.004 * jnp.cos(2 * theta) + 0.002
    assert float(harmonic_height(eta, first, per, periods)) == pytest.approx(0.06, rel=1e-5)
    # One spurious sample of +2 cm (a splash particle): max - min takes it whole, the harmonic
    # height 2/(per periods) of it at most.
    spiked = eta.at[first + 98].add(0.02)  # on a crest of the second period
    dh = float(harmonic_height(spiked, first, per, periods)) - 0.06
    assert abs(dh) <= 2 * 2 * 0.02 / (per * periods)
    assert float(wave_height(spiked, first, per, periods)) - float(
        wave_height(eta, first, per, periods)) > 0.004


def test_height_window_of_small_flume_and_its_errors():
    scene = load_scene("small_flume")
    first, per, periods = height_window(scene, 0.6)
    assert per == 50 and periods == 2
    # The window starts after the ramp (0.5 s), the front (x / c_g) and two periods.
    assert 3.0 < (first + 1) * scene["gauges.interval"] < 3.3
    with pytest.raises(ValueError, match="time.duration"):
        height_window(load_scene("small_flume", {"time.duration": 3.0}), 0.6)
    with pytest.raises(ValueError, match="gauges.interval"):
        height_window(load_scene("small_flume", {"gauges.interval": 0.03}), 0.6)


def _params(gain=1.0, delta=0.005):
    return Params(delta=jnp.float32(delta), stroke_gain=jnp.float32(gain))


def test_sgd_in_log_space_is_a_newton_step_for_a_proportional_height():
    # H = 0.05 g: the loss 0.5 (log H - log 0.06)^2 is exactly quadratic in log g, so one
    # step of sgd(1.0) lands on g = 1.2 (to float32 round-off).
    def make_loss(_cap):
        def loss(p):
            h = 0.05 * p.stroke_gain
            return 0.5 * (jnp.log(h) - math.log(0.06)) ** 2, {"height": h}
        return loss

    rows = []
    res = calibrate(make_loss, _params(0.8), ("stroke_gain",), capacity=1, iterations=10,
                    stop=lambda loss, aux: abs(aux["height"] / 0.06 - 1) < 1e-5,
                    progress=rows.append)
    assert res.converged and len(res.history) == 2 and rows == res.history
    assert float(res.params.stroke_gain) == pytest.approx(1.2, rel=1e-5)
    first = res.history[0]
    # Gradient reported in natural units: dL/dg = (log H - log H_t) / g.
    assert first["grad"]["stroke_gain"] == pytest.approx(math.log(0.04 / 0.06) / 0.8, rel=1e-5)
    assert set(first) >= {"iteration", "loss", "params", "grad", "grad_norm", "wall_s", "aux"}


def test_lbfgs_recovers_a_parameter_of_a_least_squares_misfit():
    t = jnp.linspace(0.0, 1.0, 50)

    def series(d):
        return jnp.exp(-d * 40.0 * t)

    ref = series(0.005)

    def make_loss(_cap):
        def loss(p):
            r = series(p.delta) - ref
            return jnp.sum(r * r) / jnp.sum(ref * ref), {"misfit": jnp.sqrt(jnp.sum(r * r))}
        return loss

    res = calibrate(make_loss, _params(delta=0.01), ("delta",), capacity=1, iterations=30,
                    optimizer=optax.lbfgs(learning_rate=1.0, linesearch=None), xtol=1e-4)
    assert res.converged
    assert float(res.params.delta) == pytest.approx(0.005, rel=1e-3)


def _ls_problem(series, ref):
    """make_loss for method='gauss-newton': forward(params) -> series, residual(series)."""
    scale = jnp.sqrt(jnp.sum(ref * ref))

    def make_loss(_cap):
        def residual(s):
            r = (s - ref) / scale
            return r, {"misfit": jnp.sqrt(jnp.sum(r * r))}
        return (lambda p: series(p.delta)), residual
    return make_loss


@pytest.mark.parametrize("start", [0.01, 0.0025])
def test_gauss_newton_recovers_a_parameter_from_either_side(start):
    # A decaying series: the misfit is not quadratic in log delta, but J^T J is positive, so
    # each step goes downhill and the xtol rule (predicted distance 1e-4 in log delta) stops
    # next to the answer; float32 round-off bounds the error well below 1e-3.
    t = jnp.linspace(0.0, 1.0, 50)

    def series(d):
        return jnp.exp(-d * 40.0 * t)

    res = calibrate(_ls_problem(series, series(0.005)), _params(delta=start), ("delta",),
                    capacity=1, iterations=20, xtol=1e-4, method="gauss-newton")
    assert res.converged and len(res.history) <= 10
    assert float(res.params.delta) == pytest.approx(0.005, rel=1e-3)
    losses = [r["loss"] for r in res.history]
    assert all(b < a for a, b in zip(losses[:-1], losses[1:], strict=True)), losses  # downhill
    h = res.history[0]
    # Reported gradient in natural units equals d(misfit^2)/d delta by central differences.
    ref = series(0.005)

    def misfit2(d):
        return float(jnp.sum((series(d) - ref) ** 2) / jnp.sum(ref * ref))

    fd = (misfit2(start * (1 + 1e-3)) - misfit2(start * (1 - 1e-3))) / (2e-3 * start)
    assert h["grad"]["delta"] == pytest.approx(fd, rel=1e-2)


def test_gauss_newton_halves_a_step_that_raises_the_loss():
    # r = atan(10 (log d - log 0.005)): from 2.7x off the full Gauss-Newton step overshoots
    # to where the loss is higher; it is rejected and halved until the loss drops (three
    # times), and the fit still converges.
    def make_loss(_cap):
        def residual(s):
            r = jnp.arctan(10.0 * (jnp.log(s) - math.log(0.005)))[None]
            return r, {}
        return (lambda p: p.delta), residual

    res = calibrate(make_loss, _params(delta=0.005 * math.e), ("delta",), capacity=1,
                    iterations=40, xtol=1e-5, method="gauss-newton")
    flags = [r["accepted"] for r in res.history]
    assert flags[:5] == [True, False, False, False, True], flags
    assert res.converged
    assert float(res.params.delta) == pytest.approx(0.005, rel=1e-4)


def test_gauss_newton_stops_unconverged_after_max_backtracks():
    # A residual whose derivative has the wrong sign: every step raises the loss, so after
    # max_backtracks halvings the loop stops, unconverged, at the last accepted point.
    @jax.custom_jvp
    def residual_r(s):
        return jnp.stack([s - 0.01])

    residual_r.defjvp(lambda primals, tangents: (residual_r(primals[0]),
                                                 -jnp.stack([tangents[0]])))

    def make_loss(_cap):
        return (lambda p: p.delta), (lambda s: (residual_r(s), {}))

    res = calibrate(make_loss, _params(delta=0.005), ("delta",), capacity=1, iterations=40,
                    method="gauss-newton", max_backtracks=2)
    assert not res.converged
    assert [r["accepted"] for r in res.history] == [True, False, False, False]
    assert float(res.params.delta) == pytest.approx(0.005)


def test_gauss_newton_refuses_a_loss_that_does_not_depend_on_the_parameter():
    def make_loss(_cap):
        return (lambda p: p.delta), (lambda s: (jnp.stack([0.0 * s + 1.0]), {}))

    with pytest.raises(FloatingPointError, match="does not depend on"):
        calibrate(make_loss, _params(), ("delta",), capacity=1, method="gauss-newton")


def test_gauss_newton_input_errors():
    with pytest.raises(ValueError, match="method"):
        calibrate(lambda c: None, _params(), ("delta",), capacity=1, method="newton")
    with pytest.raises(TypeError, match="forward, residual"):
        calibrate(lambda c: (lambda p: (p.delta, {})), _params(), ("delta",), capacity=1,
                  method="gauss-newton")


def test_overflow_rebuilds_the_loss_with_more_capacity():
    built = []

    def make_loss(cap):
        built.append(cap)

        def loss(p):
            if cap < 10:
                raise RolloutOverflowError("neighbour list overflowed during a rollout")
            return (p.stroke_gain - 1.0) ** 2, {}
        return loss

    res = calibrate(make_loss, _params(1.0), ("stroke_gain",), capacity=4, iterations=0,
                    resize=lambda p: 12)
    assert built == [4, 12] and res.capacity == 12 and len(res.history) == 1
    # Without resize: jaxmps.rollout.with_capacity's growth (1.5 x + 2), at most `retries`.
    built.clear()
    res = calibrate(make_loss, _params(1.0), ("stroke_gain",), capacity=4, iterations=0)
    assert built == [4, 8, 14] and res.capacity == 14
    built.clear()
    with pytest.raises(RolloutOverflowError):
        calibrate(make_loss, _params(1.0), ("stroke_gain",), capacity=4, iterations=0,
                  retries=1)
    assert built == [4, 8]


def test_the_old_names_still_import_from_calibrate():
    import importlib

    import jaxmps
    from jaxmps import estimators, optimize

    cal = importlib.import_module("jaxmps.calibrate")  # the module, not jaxmps.calibrate()

    for name in ("harmonic_height", "height_window", "incident_height", "wave_height"):
        assert getattr(cal, name) is getattr(estimators, name)
    assert cal.Calibration is optimize.Calibration is jaxmps.Calibration
    assert jaxmps.calibrate_stroke is cal.calibrate_stroke


def test_bad_fit_and_nonpositive_start_are_refused():
    def make_loss(_cap):
        return lambda p: (p.delta, {})

    with pytest.raises(ValueError, match="fit"):
        calibrate(make_loss, _params(), ("strokegain",), capacity=1)
    with pytest.raises(ValueError, match="stroke_gain"):
        calibrate(make_loss, _params(gain=0.0), ("stroke_gain",), capacity=1)


@pytest.mark.slow
def test_a_real_rollout_overflow_raises_and_names_the_capacity():
    scene = load_scene("small_flume", {"time.duration": 0.04})
    run = make_rollout(scene, capacity=3)
    with pytest.raises(Exception, match="overflowed during a rollout with capacity 3"):
        np.asarray(run(_params()))


def _cli(args):
    return main(["calibrate", *args])


@pytest.mark.parametrize("args, needle", [
    (["--gauge", "0.7"], "--gauge"),
    (["--start-gain", "-1"], "--start-gain"),
    (["--iterations", "0"], "--iterations"),
    (["--tol", "2"], "--tol"),
    (["--members", "0"], "--members"),
    (["--spread", "0.5"], "--spread"),
    (["--target-height", "0"], "--target-height"),
    (["--set", "time.duration=3.0"], "time.duration"),
    (["--set", "wave.hieght=0.1"], "wave.height"),
    (["hydrostatic"], "wavemaker"),
])
def test_calibrate_cli_bad_input_exits_2_with_one_line(tmp_path, capsys, args, needle):
    out = tmp_path / "c.json"
    assert _cli([*args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and "Traceback" not in err[0]
    assert not out.exists()


def test_calibrate_cli_does_not_overwrite(tmp_path, capsys):
    out = tmp_path / "c.json"
    out.write_text("keep")
    assert _cli(["--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err and out.read_text() == "keep"


def test_incident_height_separates_a_reflected_wave():
    # eta_j = a cos(w t - k x_j) + Kr a cos(w t + k x_j + phi): one gauge reads between
    # (1 - Kr) and (1 + Kr) times the incident height, the three-gauge separation reads it
    # exactly (to float32 round-off) and agrees with the numpy reference in jaxmps.metrics.
    from jaxmps import metrics

    per, periods, first = 50, 4, 10
    k, a, kr, phi = 4.6, 0.03, 0.3, 0.7
    xs = [0.45, 0.6, 0.75]
    t = jnp.arange(first + per * periods) * (1.0 / per)
    w = 2 * jnp.pi
    eta = jnp.stack([a * jnp.cos(w * t - k * x) + kr * a * jnp.cos(w * t + k * x + phi)
                     + 0.004 * jnp.cos(2 * (w * t - k * x)) for x in xs], axis=1)
    h = float(incident_height(eta, xs, k, first, per, periods))
    assert h == pytest.approx(2 * a, rel=1e-5)
    singles = [float(harmonic_height(eta[:, j], first, per, periods)) for j in range(3)]
    assert max(abs(s / (2 * a) - 1) for s in singles) > 0.1  # the reflection is visible
    sl = slice(first, first + per * periods)
    ref = metrics.reflection_three_gauge(np.asarray(t[sl]), np.asarray(eta[sl]).T,
                                         np.asarray(xs), k, float(w))
    assert 2 * ref["a_incident"] == pytest.approx(h, rel=1e-5)
    with pytest.raises(ValueError, match=">= 3"):
        incident_height(eta[:, :2], xs[:2], k, first, per, periods)


def _fake_flume(monkeypatch, scene, height_of_gain, seen):
    """Replace the rollout of calibrate_stroke by a progressive regular wave whose height at
    the gauges is height_of_gain(g): the ensemble plumbing without a particle simulation.
    ``seen`` collects the gains each forward call receives."""
    import importlib

    from jaxmps import wavetheory

    cal = importlib.import_module("jaxmps.calibrate")  # the module, not jaxmps.calibrate()

    cfg = scene.compile()
    xs = jnp.asarray(cfg.gauges.x)
    n = cfg.time.n_samples
    t = (jnp.arange(n) + 1) * cfg.time.sample_interval
    k = wavetheory.wavenumber(cfg.wave.period, cfg.geometry.depth, g=cfg.physics.g)
    w = 2 * jnp.pi / cfg.wave.period

    def make_rollout(_scene, _cap, truncate_samples=None):
        def run(p):
            jax.debug.callback(lambda g: seen.append(float(g)), p.stroke_gain)
            return 0.5 * height_of_gain(p.stroke_gain) * jnp.cos(w * t[:, None] - k * xs)
        return run

    monkeypatch.setattr(cal, "make_rollout", make_rollout)
    monkeypatch.setattr(cal, "size_capacity", lambda _s, _p, _m=1.25: 8)


def test_ensemble_calibration_fits_the_members_mean_height(monkeypatch):
    # A rough height: H = 0.05 g (1 + 0.04 sin(2 pi g / 0.0023)), 4 % wiggles 0.2 % of the
    # gain apart as in small_flume's runs, which the truncated derivative does not see (it
    # keeps the direct response, here 0.05 g). The ensemble of 9 members over +-1 % averages
    # the wiggle down to 0.4-0.6 % of the height, and its rows report the members' mean, spread
    # and standard error.
    from jaxmps.calibrate import calibrate_stroke, member_factors

    scene = load_scene("small_flume", {"gauges.x": [0.45, 0.6, 0.75]})

    def rough(g):
        return 0.05 * g * (1 + jax.lax.stop_gradient(0.04 * jnp.sin(2 * jnp.pi * g / 0.0023)))

    seen = []
    _fake_flume(monkeypatch, scene, rough, seen)
    res = calibrate_stroke(scene, 0.6, 0.06, start_gain=0.8, members=9, spread=0.01,
                           iterations=10, tol=0.01, truncate=None)
    f = member_factors(9, 0.01)
    assert f[0] == pytest.approx(math.exp(-0.01)) and f[4] == 1.0 and len(f) == 9
    row = res.history[0]
    hs = np.asarray(rough(jnp.asarray(0.8 * f, jnp.float32)))
    assert row["aux"]["height"] == pytest.approx(float(np.mean(hs)), rel=1e-5)
    assert row["aux"]["height_sd"] == pytest.approx(float(np.std(hs, ddof=1) / np.mean(hs)),
                                                    rel=1e-3)
    assert row["aux"]["height_se"] == pytest.approx(row["aux"]["height_sd"] / 3, rel=1e-5)
    assert sorted(seen[:9]) == pytest.approx(sorted(0.8 * f), rel=1e-6)
    assert res.converged and abs(res.history[-1]["aux"]["height_error"]) <= 0.01
    g_fit = float(res.params.stroke_gain)
    assert g_fit == pytest.approx(1.2, rel=0.01)  # where the smooth 0.05 g meets 0.06 m
    # The incident estimator on the same (progressive) wave gives the same height.
    inc = calibrate_stroke(scene, [0.45, 0.6, 0.75], 0.06, start_gain=0.8, members=3,
                           height="incident", iterations=0, truncate=None)
    r0 = inc.history[0]["aux"]
    assert r0["height"] == pytest.approx(r0["height_harmonic"], rel=1e-4)


def test_calibrate_stroke_refuses_bad_ensemble_and_array_input():
    from jaxmps.calibrate import calibrate_stroke

    scene = load_scene("small_flume", {"gauges.x": [0.45, 0.6, 0.75]})
    for kw, needle in (({"members": 0}, "members"), ({"members": 2.5}, "members"),
                       ({"spread": 0.5}, "spread"), ({"height": "mean"}, "height"),
                       ({"height": "incident"}, ">= 3 gauges"),
                       ({"gauge": [0.45, 0.6]}, "sequence only")):
        args = {"gauge": 0.6, **kw}
        with pytest.raises(ValueError, match=needle):
            calibrate_stroke(scene, args.pop("gauge"), **args)
    with pytest.raises(ValueError, match="repeats"):
        calibrate_stroke(scene, [0.45, 0.6, 0.6], height="incident")

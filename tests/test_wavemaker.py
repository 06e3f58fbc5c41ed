"""Paddle motion: the first- and second-order piston signals differ by exactly the Madsen term
(scaled by gain^2), the velocity is the time derivative, the ramp starts from rest."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxmps import load_scene, wavetheory
from jaxmps.wavemaker import make_paddle as _make_paddle


def make_paddle(scene):
    cfg = scene.compile()
    return _make_paddle(cfg.wave, cfg.wavemaker, cfg.time.dt)


def paddles():
    s2 = load_scene("stokes2")
    s1 = load_scene("stokes2", {"wave.order": 1})
    return make_paddle(s2), make_paddle(s1), s2


def test_orders_differ_by_madsen_term():
    p2, p1, sc = paddles()
    case = wavetheory.describe(0.15, 2.0, 0.64, g=sc["physics.g"])
    t = jnp.linspace(3.0, 9.0, 301)  # after the ramp
    for gain in (1.0, 0.8):
        x2, _ = p2.signal(t, jnp.asarray(gain))
        x1, _ = p1.signal(t, jnp.asarray(gain))
        madsen = gain**2 * case.madsen_x2 * np.sin(2 * case.omega * np.asarray(t))
        assert np.allclose(np.asarray(x2 - x1), madsen, atol=1e-7)  # float32 round-off
    assert p2.amp2 == pytest.approx(1.903e-3, rel=2e-3)  # REFERENCE section 7 (g = 9.807)


def test_velocity_is_derivative_and_ramp_starts_at_rest():
    p2, _, _ = paddles()
    f = jax.vmap(jax.grad(lambda t: p2.signal(t, jnp.asarray(1.0))[0]))
    t = jnp.linspace(0.01, 5.0, 97)
    _, v = p2.signal(t, jnp.asarray(1.0))
    assert np.allclose(np.asarray(f(t)), np.asarray(v), atol=1e-5)
    x0, v0 = p2.signal(jnp.asarray(0.0), jnp.asarray(1.0))
    assert float(x0) == 0.0 and float(v0) == 0.0


def test_flap_rotates_about_the_hinge():
    sc = load_scene("stokes2", {"wavemaker.kind": "flap", "wave.order": 1})
    p = make_paddle(sc)
    base = jnp.asarray([[0.0, 0.0], [-0.01, 0.32], [0.0, 0.64]])
    pos, vel = p.place(base, jnp.asarray(2.5), jnp.asarray(1.0))
    x, _ = p.signal(jnp.asarray(2.5), jnp.asarray(1.0))
    assert np.allclose(np.asarray(pos[0]), 0.0)  # hinge fixed
    assert float(pos[2, 0]) == pytest.approx(0.64 * np.sin(np.arctan(float(x) / 0.64)), rel=1e-5)
    r = np.linalg.norm(np.asarray(pos), axis=1)
    assert np.allclose(r, np.linalg.norm(np.asarray(base), axis=1), rtol=1e-6)  # rigid
    assert abs(float(jnp.sum(vel[1] * pos[1]))) < 1e-6  # velocity normal to the radius


@pytest.mark.parametrize("kind", ["piston", "flap"])
def test_fluid_behind_the_face_is_put_back_on_it(kind):
    # A fluid particle inside the paddle (the l0 = 0.008 m flume's failure: one slipped under the
    # paddle's lowest particles and was squeezed out behind it) goes onto the face with no
    # velocity into the paddle; particles in front, non-fluid ones and any above the paddle's
    # top are returned bit for bit.
    over = {"wave.order": 1} if kind == "piston" else {"wavemaker.kind": "flap", "wave.order": 1}
    sc = load_scene("stokes2", over)
    p = make_paddle(sc)
    t, g = jnp.asarray(2.5), jnp.asarray(1.0)
    x, dx = p.signal(t, g)
    if kind == "piston":
        normal, v_face_at = np.array([1.0, 0.0]), (lambda q: float(dx))
        face = lambda z: (float(x), z)  # noqa: E731
    else:
        th = float(np.arctan(float(x) / 0.64))
        dth = float(dx) / 0.64 / (1.0 + (float(x) / 0.64) ** 2)
        normal = np.array([np.cos(th), -np.sin(th)])
        face = lambda z: (z * np.tan(th), z)  # noqa: E731
        v_face_at = lambda q: dth * float(q @ np.array([np.sin(th), np.cos(th)]))  # noqa: E731
    f0, f1 = np.array(face(0.004)), np.array(face(0.3))
    pos = np.array([f0 - 0.003 * normal,          # behind, moving into the paddle
                    f1 - 0.002 * normal,          # behind, moving away from it
                    f1 + 0.010 * normal,          # in front
                    f1 - 0.005 * normal,          # behind, but a wall particle
                    np.array(face(0.9)) - 0.005 * normal])  # behind, above the paddle's top
    vel = np.array([[-0.3, 0.1], [0.5, 0.0], [-0.2, 0.0], [-0.2, 0.0], [-0.2, 0.0]])
    mask = np.array([True, True, True, False, True])
    out_p, out_v = p.keep_in_front(jnp.asarray(pos), jnp.asarray(vel), jnp.asarray(mask), t, g,
                                   0.8)
    out_p, out_v = np.asarray(out_p), np.asarray(out_v)
    for i in (0, 1):  # on the face: zero signed distance, tangential position kept
        d = (out_p[i] - np.array(face(0.0))) @ normal
        assert abs(d) < 1e-6
        assert np.allclose(out_p[i] - pos[i], (out_p[i] - pos[i]) @ normal * normal, atol=1e-7)
    u0 = out_v[0] @ normal - v_face_at(out_p[0])
    assert abs(u0) < 1e-6  # was moving into the paddle: now moves with its face
    assert np.allclose(out_v[0] - vel[0], (out_v[0] - vel[0]) @ normal * normal, atol=1e-7)
    assert np.array_equal(out_v[1], vel[1].astype(out_v.dtype))  # already moving away: kept
    for i in (2, 3, 4):
        assert np.array_equal(out_p[i], pos[i].astype(out_p.dtype))
        assert np.array_equal(out_v[i], vel[i].astype(out_v.dtype))

"""Paddle motion: the first- and second-order piston signals differ by exactly the Madsen term
(scaled by gain^2), the velocity is the time derivative, the ramp starts from rest."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxmps import load_scene, wavetheory
from jaxmps.wavemaker import make_paddle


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

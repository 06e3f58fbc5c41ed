"""The jax 0.10.2 CPU miscompile (jax-ml/jax#39103) must not be present: pin jax 0.10.1."""

import subprocess
import sys

import jax

CANARY = """
import jax, jax.numpy as jnp
n = 16385
x = jnp.stack((jnp.arange(n, dtype=jnp.float64), jnp.zeros(n), jnp.zeros(n)), axis=1)
f = jax.vmap(lambda row: jnp.sum((jnp.eye(3) @ row) ** 2))
eager, jitted = float(f(x)[-1]), float(jax.jit(f)(x)[-1])
assert eager == jitted == 268435456.0, (eager, jitted)
print("ok")
"""


def test_pinned_versions():
    import jax_md  # noqa: F401

    assert jax.__version__ == "0.10.1"
    import jaxlib

    assert jaxlib.__version__ == "0.10.1"


def test_vmapped_matvec_reduction_is_not_miscompiled():
    # float64 needs x64, set in a fresh interpreter so the rest of the suite stays float32.
    out = subprocess.run([sys.executable, "-c", CANARY], capture_output=True, text=True,
                         env={"JAX_ENABLE_X64": "1", "JAX_PLATFORMS": "cpu",
                              "PATH": "/usr/bin:/bin"}, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"

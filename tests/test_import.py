"""Start-up: importing jaxmps loads only the jax-md modules it uses (partition, space and
their helpers), not jax_md/__init__'s every module (11 s of each CLI start, notebook
kernel and subprocess here, beside one other job); a later ``import jax_md`` still gives the
whole package, with the same partition module jaxmps holds."""

import subprocess
import sys

PROBE = """
import sys
import jaxmps
loaded = sorted(k for k in sys.modules if k.startswith("jax_md"))
assert "jax_md" not in sys.modules, loaded
assert "jax_md.rigid_body" not in sys.modules and "jax_md.energy" not in sys.modules, loaded
import jax_md
from jaxmps import neighbors
assert jax_md.partition is neighbors.partition and jax_md.space is neighbors.space
assert hasattr(jax_md, "energy") and hasattr(jax_md.partition, "neighbor_list")
print("ok", loaded)
"""


def test_jaxmps_does_not_import_all_of_jax_md():
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.startswith("ok"), out.stdout

"""The plots choose no matplotlib backend and keep no pyplot state (issue 30: in a
notebook, ``matplotlib.use("Agg")`` on import made the inline figures show nothing):
every plot module imports and draws under the caller's backend, returning a Figure that
saves by itself. In a fresh interpreter, with MPLBACKEND set to a backend that is not Agg."""

import json
import os
import pkgutil
import subprocess
import sys

import jaxblade.plots

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MODULES = sorted(f"jaxblade.plots.{m.name}" for m in pkgutil.iter_modules(jaxblade.plots.__path__))


def test_plot_modules_keep_the_callers_backend():
    assert "jaxblade.plots.variance" in MODULES and "jaxblade.plots.readings" in MODULES
    code = f"""
import importlib, io, json, sys
import matplotlib
before = matplotlib.get_backend()
for m in {MODULES!r}:
    importlib.import_module(m)
from jaxblade.plots.variance import plot_variance_panels
c = dict(label="a", method="onera-exact", psi_over_pi=[0.0, 1.0, 2.0], var_w_in2=[1.0, 2.0, 1.0],
         var_phi_deg2=[0.5, 0.7, 0.5])
fig = plot_variance_panels([c], "t")
buf = io.BytesIO()
fig.savefig(buf, format="png")
print(json.dumps([before, matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules, type(fig).__name__,
                  buf.getvalue()[:4].hex()]))
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300,
                       env=dict(os.environ, PYTHONPATH=ROOT, MPLBACKEND="svg"))
    assert r.returncode == 0, r.stderr[-2000:]
    before, after, pyplot, kind, magic = json.loads(r.stdout.strip().splitlines()[-1])
    assert before == "svg" and after == "svg"
    assert not pyplot  # no pyplot figure manager: nothing to close, no global state
    assert kind == "Figure" and magic == "89504e47"  # a PNG, written without pyplot

"""Import latency (issue 17): ``import jaxblade`` (and the CLI's ``jaxblade.cli.main``)
load neither scipy.optimize nor optax nor scipy.integrate / scipy.linalg; the modules
that need them (flutter, the fit, the mode shapes' roots, the band quadrature) import
them where they are used. Checked in a fresh interpreter (sys.modules)."""

import json
import os
import subprocess
import sys
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HEAVY = ("optax", "scipy.optimize", "scipy.integrate", "scipy.linalg")


@pytest.mark.slow
def test_import_jaxblade_loads_no_optimizer():
    code = ("import json, sys, jaxblade, jaxblade.api, jaxblade.cli.main; "
            f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300,
                       env=dict(os.environ, PYTHONPATH=ROOT))
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads(r.stdout.strip().splitlines()[-1]) == []


@pytest.mark.slow
def test_import_starts_no_xla_backend():
    # jax.distributed.initialize (the multi-process Monte Carlo) must come before any JAX
    # computation: importing the package (every module the CLI loads) may not run one
    code = ("import jaxblade, jaxblade.api, jaxblade.cli.main, jaxblade.periodic.classical_rotational, "
            "jaxblade.mc.rotational_superposed; from jax._src import xla_bridge as xb; "
            "print(bool(xb._backends))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300,
                       env=dict(os.environ, PYTHONPATH=ROOT))
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.strip().splitlines()[-1] == "False"


def run_python(code: str):
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300,
                       env=dict(os.environ, PYTHONPATH=ROOT))
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


# argv -> the exit status argparse gives it (0: --help / --version, 2: an argument error)
NO_JAX_ARGV = [(["--help"], 0), (["--version"], 0), (["variance", "--help"], 0), (["paper", "--help"], 0),
               (["gust", "--help"], 0), (["variance", "--method", "nope"], 2), (["flutter", "--u-max"], 2)]


def test_help_version_and_argument_errors_import_no_jax():
    # issue 30: `jaxblade --help` took 5.5 s because JAX was imported before the arguments
    # were parsed; the console script's own path (entry: parse, then start JAX)
    code = ("import contextlib, io, json, sys\n"
            "from jaxblade.cli.main import entry\n"
            f"out = []\n"
            f"for argv, want in {NO_JAX_ARGV!r}:\n"
            "    sys.argv = ['jaxblade', *argv]\n"
            "    with contextlib.redirect_stdout(io.StringIO()) as o, contextlib.redirect_stderr(io.StringIO()) as e:\n"
            "        try:\n"
            "            rc = entry()\n"
            "        except SystemExit as exc:\n"
            "            rc = exc.code\n"
            "    out.append([argv, rc, want, len(o.getvalue() + e.getvalue()) > 0])\n"
            "out.append(sorted(m for m in ('jax', 'jaxlib', 'numpy', 'scipy') if m in sys.modules))\n"
            "print(json.dumps(out))")
    *runs, loaded = run_python(code)
    for argv, rc, want, said in runs:
        assert rc == want and said, (argv, rc)
    assert loaded == []

"""jaxblade.jax_config: float64, synchronous CPU dispatch and the package's XLA flags, set
by every module of ours that uses JAX (directly or through another of ours) before it
computes."""

import json
import os
import subprocess
import sys

from .test_imports import ROOT, run_python
import pytest


@pytest.mark.slow
def test_a_core_module_alone_switches_float64_on_and_async_dispatch_off():
    out = run_python("import json, jax\n"
                     "assert not jax.config.jax_enable_x64\n"
                     "import jaxblade.integrate.rk4\n"
                     "print(json.dumps([bool(jax.config.jax_enable_x64), bool(jax.config.read('jax_cpu_enable_async_dispatch'))]))")
    assert out == [True, False]


def _module_imports():
    """module name -> (imports jax at its top level, the jaxblade modules it imports there)."""
    import ast

    mods = {}
    for dirpath, _, files in os.walk(os.path.join(ROOT, "jaxblade")):
        for f in files:
            if not f.endswith(".py"):
                continue
            path = os.path.join(dirpath, f)
            parts = os.path.relpath(path, ROOT)[:-3].split(os.sep)
            pkg = parts[:-1]
            if parts[-1] == "__init__":
                parts = parts[:-1]
            deps, uses_jax = set(), False
            for node in ast.parse(open(path).read()).body:
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom):
                    base = pkg[: len(pkg) - node.level + 1] if node.level else []
                    m = ".".join(base + ([node.module] if node.module else []))
                    names = [m] + [f"{m}.{a.name}" for a in node.names]
                else:
                    continue
                uses_jax |= any(n == "jax" or n.startswith("jax.") for n in names)
                deps |= {n for n in names if n.startswith("jaxblade")}
            mods[".".join(parts)] = (uses_jax, deps)
    return mods


def test_every_module_using_jax_sets_float64_first():
    # the package's top level is lazy: float64 comes from jaxblade.jax_config, which each
    # module that imports JAX must import itself (directly or through another of ours),
    # so that `from jaxblade.integrate.rk4 import ...` alone also computes in float64
    mods = _module_imports()

    def reaches(name, seen):
        for d in mods.get(name, (False, set()))[1]:
            if d in mods and d not in seen:
                seen.add(d)
                reaches(d, seen)
        return seen

    def imported_with(name):  # the module and its packages' __init__ (jaxblade's own is lazy)
        parts, seen = name.split("."), set()
        for i in range(2, len(parts) + 1):
            reaches(".".join(parts[:i]), seen)
        return seen

    faces = ("jaxblade.cli", "jaxblade.report", "jaxblade.plots")
    missing = [n for n, (uses_jax, _) in mods.items()
               if uses_jax and n != "jaxblade.jax_config" and not n.startswith(faces)
               and "jaxblade.jax_config" not in imported_with(n)]
    assert missing == []


@pytest.mark.slow
def test_float64_results_do_not_depend_on_how_the_package_is_imported():
    # x64 is switched on process-wide by jaxblade.jax_config: the same numbers whether the
    # caller imported JAX first (x64 off by JAX's default) or reached a core module directly
    # (Table 1's blade as printed: the calibration's root search would only add time)
    def frequencies(prelude):
        return run_python(prelude + "\nimport json, jax, numpy as np\n"
                    "from jaxblade.params import Sizes, raw_blade\n"
                    "from jaxblade.structure.galerkin import natural_frequencies\n"
                    "f, _ = natural_frequencies(raw_blade(), Sizes(n_flap=2, n_torsion=2))\n"
                    "print(json.dumps([str(f.dtype), bool(jax.config.jax_enable_x64), np.asarray(f).tolist()]))")

    a = frequencies("import jax\nassert not jax.config.jax_enable_x64")
    b = frequencies("import jaxblade")
    assert a[:2] == ["float64", True]
    assert a == b


def test_package_xla_flags_are_added_unless_named():
    from jaxblade.jax_config import XLA_CPU_FLAGS, with_package_flags

    assert XLA_CPU_FLAGS == {"xla_cpu_enable_concurrency_optimized_scheduler": "false",
                             "xla_cpu_use_fusion_emitters": "false"}
    ours = "--xla_cpu_enable_concurrency_optimized_scheduler=false --xla_cpu_use_fusion_emitters=false"
    assert with_package_flags("") == ours
    assert with_package_flags(" --xla_force_host_platform_device_count=2 ") == (
        "--xla_force_host_platform_device_count=2 " + ours)
    own = "--xla_cpu_enable_concurrency_optimized_scheduler=true --xla_cpu_use_fusion_emitters=true"
    assert with_package_flags(own) == own  # a user's own settings are kept
    assert with_package_flags("--xla_cpu_use_fusion_emitters=true") == (
        "--xla_cpu_use_fusion_emitters=true --xla_cpu_enable_concurrency_optimized_scheduler=false")
    assert XLA_CPU_FLAGS.items() <= dict(f[2:].partition("=")[::2] for f in os.environ["XLA_FLAGS"].split()).items()


#: the harmonic-balance responses at 11 bins of 0.1 Hz from 0.05 Hz: the bins whose period
#: map is not a contraction when `jaxblade variance --case examples/uav_wing.toml --bins
#: 200 --azimuth-bins 4` runs, the input at which XLA's concurrency-optimized CPU scheduler
#: left the program waiting forever with every thread idle (jaxlib 0.10.2)
HILL_11_BINS = """
import json, jax, jax.numpy as jnp, numpy as np
import jaxblade
from jaxblade.periodic.exact import classical_hill_responses
case = jaxblade.load_case("examples/uav_wing.toml")
f_hz = 0.05 + 0.1 * np.arange(11)
y, cond, tail = jax.jit(lambda c, f: classical_hill_responses(c, n_azimuth=4, f_hz=f))(case, jnp.asarray(f_hz))
print(json.dumps([list(np.shape(y)), bool(np.all(np.isfinite(np.asarray(y)))), float(np.max(np.asarray(cond)))]))
"""


@pytest.mark.slow
def test_the_harmonic_balance_program_that_hung_returns():
    """Run in a process of its own with a time limit, so that a hang fails this test
    instead of stopping the suite; about 20 s where it returns. A race: with the
    scheduler on, this script hung in 3 runs of 4 (with it off, 12 of 12 returned)."""
    env = dict(os.environ, PYTHONPATH=ROOT)
    env["XLA_FLAGS"] = " ".join(f for f in env.get("XLA_FLAGS", "").split()
                                if "concurrency_optimized_scheduler" not in f)  # the package's default
    try:
        r = subprocess.run([sys.executable, "-c", HILL_11_BINS], capture_output=True, text=True, cwd=ROOT,
                           timeout=120, env=env)
    except subprocess.TimeoutExpired:
        pytest.fail("the 11-bin harmonic-balance program did not return in 120 s (it returns in about 20 s)")
    assert r.returncode == 0, r.stderr[-2000:]
    shape, finite, cond = json.loads(r.stdout.strip().splitlines()[-1])
    assert shape == [11, 4, 4] and finite and 1.0 < cond < 1e8

"""jaxblade.jax_config: float64 and synchronous CPU dispatch, set by every module of ours
that uses JAX (directly or through another of ours) before it computes."""

import os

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

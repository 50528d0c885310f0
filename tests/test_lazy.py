"""jaxblade.lazy: a module stands in for itself until an attribute is read, so that the
package's top level and the command line's parser import no JAX."""

import subprocess
import sys

from jaxblade.lazy import Deferred, deferred

from .test_imports import run_python
import pytest


def test_deferred_imports_on_the_first_attribute_only():
    code = ("import sys\n"
            "from jaxblade.lazy import deferred\n"
            "d = deferred('fractions')\n"
            "before = 'fractions' in sys.modules\n"
            "x = d.Fraction(3, 6)\n"
            "print(before, 'fractions' in sys.modules, x)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "True", "1/2"]


def test_deferred_names_its_module_and_raises_for_a_missing_attribute():
    d = deferred("json")
    assert isinstance(d, Deferred) and repr(d) == "<deferred module 'json'>"
    try:
        d.no_such_name
    except AttributeError as e:
        assert "no_such_name" in str(e)
    else:
        raise AssertionError("a missing attribute of the deferred module was not refused")


@pytest.mark.slow
def test_import_jaxblade_is_lazy_and_the_api_names_resolve():
    code = ("import json, sys, jaxblade\n"
            "before = 'jax' in sys.modules\n"
            "from jaxblade import variance, Case, natural_frequencies\n"
            "import jax\n"
            "print(json.dumps([before, jaxblade.variance is variance, jaxblade.Case is Case,\n"
            "                  jaxblade.structure.galerkin.natural_frequencies is natural_frequencies,\n"
            "                  sorted(set(jaxblade.__all__) - set(dir(jaxblade))), bool(jax.config.jax_enable_x64)]))")
    before, same_variance, same_case, same_nf, missing, x64 = run_python(code)
    assert before is False
    assert same_variance and same_case and same_nf and missing == [] and x64 is True

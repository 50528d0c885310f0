"""jaxblade.choices: the allowed values of the string options, in a module that imports
no JAX, agree with the registries of the modules that use them."""

import subprocess
import sys


def test_method_names_of_the_parser_are_the_registry():
    from jaxblade import api
    from jaxblade.choices import METHOD_NAMES

    assert tuple(api.METHODS) == METHOD_NAMES


def test_choices_imports_no_jax():
    code = "import sys, jaxblade.choices; print(sorted(m for m in ('jax', 'numpy') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]"


def test_an_unknown_rotor_choice_is_refused_with_the_allowed_values():
    from jaxblade.choices import FIELD_SPECTRA, ROTOR_TURBULENCE
    from jaxblade.errors import InputError
    from jaxblade.params import Rotor

    for field, allowed in (("turbulence", ROTOR_TURBULENCE), ("field_spectrum", FIELD_SPECTRA)):
        try:
            Rotor(**{field: "nope"})
        except InputError as e:
            assert e.name.endswith(field) and e.value == "nope"
            assert all(a in e.allowed for a in allowed)
        else:
            raise AssertionError(f"Rotor({field}='nope') was not refused")

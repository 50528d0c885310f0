"""jaxblade.errors: the one bad-input error names the parameter, the value and what is
allowed; the public entry raises it before anything is compiled."""

import pytest

import jaxblade
from jaxblade.errors import DistributedError, InputError, UnstableSystemError

from .compiles import compiles


def test_input_error_names_the_parameter_the_value_and_what_is_allowed():
    e = InputError("u0", -1.0, "a speed > 0 (m/s)", where="case.toml [flow]")
    assert (e.name, e.value, e.allowed, e.where) == ("u0", -1.0, "a speed > 0 (m/s)", "case.toml [flow]")
    assert str(e) == "case.toml [flow]: u0 = -1.0 is not allowed; expected a speed > 0 (m/s)"
    assert isinstance(e, ValueError)
    assert str(InputError("bins", "x", "an integer")) == "bins = 'x' is not allowed; expected an integer"


def test_unstable_and_distributed_errors_carry_their_fields():
    e = UnstableSystemError("unstable", multiplier=1.2 + 0.1j, growth_rate=0.5, modes=["flap 1"], n_steps=800)
    assert (e.multiplier, e.growth_rate, e.modes, e.n_steps, str(e)) == (1.2 + 0.1j, 0.5, ["flap 1"], 800, "unstable")
    assert isinstance(e, RuntimeError) and isinstance(DistributedError("lost"), RuntimeError)


@pytest.mark.parametrize("method, opts, name", [("onera-fast", {}, "method"),
                                                ("onera-exact", {"n_azimuth": 0}, "n_azimuth"),
                                                ("onera-mc", {"n_realizations": -3}, "n_realizations")])
def test_the_public_entry_refuses_before_any_compile(method, opts, name):
    case = jaxblade.default_case(n_flap=1, n_torsion=1)
    with compiles() as n, pytest.raises(InputError) as e:
        jaxblade.variance(case, method, **opts)
    assert e.value.name == name and n() == 0

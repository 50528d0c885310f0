"""The builder (jaxblade.systems.build): a case read once, the one place where a rotor
case is told from the paper's nonrotating blade.

Checks: each case gets its flight (no rotor: the paper's blade, its case as given; a
rotor: the case on the rotor's stream, once however often it is applied); the "no
rotor" spin is the nonrotating structure bit for bit; the deterministic inputs (theta0 B
for the paper's blade, none in the lifted plan for a rotor); the refusals name
Case.rotor before any compile.
"""

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxblade as jb
from jaxblade.aero.rotor import R_REF_FRACTION, tip_radius
from jaxblade.aero.stream import pulsating_stream
from jaxblade.errors import InputError
from jaxblade.params import Rotor
from jaxblade.structure.galerkin import structural_matrices
from jaxblade.systems import build
from jaxblade.systems.classical import PulsatingStream, RotorStream

SIZES = dict(n_flap=1, n_torsion=1, n_elements=2, n_bins=4)


def _rotor_case(**kw):
    c = jb.default_case(**SIZES)
    return dataclasses.replace(c, rotor=Rotor(speed=2 * math.pi * 8.0, hub_radius=0.25, advance_ratio=0.1,
                                              collective=math.radians(4.0), **kw))


@pytest.mark.slow
def test_each_case_gets_its_flight_and_its_stream():
    c, rc = jb.default_case(**SIZES), _rotor_case()
    assert build.flight(c) is build.NONROTATING and build.flight(rc) is build.FORWARD_FLIGHT
    assert build.rotor_case(c) is c
    on = build.rotor_case(rc)
    # the reference station's stream: u0 = Omega_R r_ref, mu = mu_R R_tip / r_ref, Omega = Omega_R
    r_ref = R_REF_FRACTION * (0.25 + float(rc.blade.R))
    assert float(on.flow.u0) == pytest.approx(2 * math.pi * 8.0 * r_ref, rel=1e-15)
    assert float(on.flow.mu) == pytest.approx(0.1 * float(tip_radius(rc)) / r_ref, rel=1e-15)
    assert float(on.flow.omega) == 2 * math.pi * 8.0
    assert build.rotor_case(on) == on  # idempotent
    assert isinstance(build.classical_stream(c), PulsatingStream)
    assert isinstance(build.classical_stream(rc), RotorStream)


def test_the_no_rotor_spin_is_the_nonrotating_structure():
    # spin(case) of the paper's blade: a Rotor at zero speed, its hub at the axis, whose
    # stiffening is zero (the structure of no rotor, bit for bit)
    c = jb.default_case(**SIZES)
    s = build.spin(c)
    assert float(s.speed) == 0.0 and float(s.hub_radius) == 0.0
    a, b = structural_matrices(c.blade, c.sizes), structural_matrices(c.blade, c.sizes, s)
    for name in ("M", "C", "K"):
        np.testing.assert_array_equal(np.asarray(getattr(a, name)), np.asarray(getattr(b, name)))
    rc = _rotor_case()
    assert build.spin(rc) is rc.rotor


@pytest.mark.slow
def test_the_deterministic_inputs_of_each_flight():
    c = jb.default_case(**SIZES)
    system = build.onera_system(c)
    Ab = build.onera_mean_input(c, system)
    t = 0.037
    U, Ud = pulsating_stream(c.flow, t)
    A0, B0 = system.AB(U, Ud)
    A, b = Ab(t)
    np.testing.assert_array_equal(np.asarray(A), np.asarray(A0))
    np.testing.assert_array_equal(np.asarray(b), np.asarray(c.flow.theta0 * B0))
    assert float(build.lifted_theta0(c)) == float(c.flow.theta0)
    assert build.lifted_theta0(_rotor_case()) == 0.0
    # a rotor in hover with no pitch and no inflow has no deterministic input
    rc = build.rotor_case(dataclasses.replace(_rotor_case(), rotor=Rotor(speed=2 * math.pi * 8.0, hub_radius=0.25)))
    _, b = jax.jit(lambda t: build.onera_mean_input(rc, build.onera_system(rc))(t))(t)
    assert float(jnp.max(jnp.abs(b))) == 0.0


def test_refusals_name_case_rotor():
    c, rc = jb.default_case(**SIZES), _rotor_case()
    build.not_for_rotor(c, "flutter")
    with pytest.raises(InputError, match="Case.rotor"):
        build.not_for_rotor(rc, "flutter")
    build.require_rotor(rc, "the rotor stability sweep", "flutter")
    with pytest.raises(InputError, match="Case.rotor.*a nonrotating blade: flutter"):
        build.require_rotor(c, "the rotor stability sweep", "flutter")
    # the classical forward flight: the rotor's limits and the classical model's own
    build.check_classical_rotor(dataclasses.replace(c, classical=jb.Classical(gust_force="u2")))
    with pytest.raises(InputError, match="Classical.gust_force"):
        build.check_classical_rotor(dataclasses.replace(rc, classical=jb.Classical(gust_force="u2")))
    with pytest.raises(InputError, match="Rotor.turbulence"):
        build.check_classical_rotor(_rotor_case(turbulence="rotational"))
    build.check_classical_rotor(_rotor_case(turbulence="rotational"), rotational=True)
    with pytest.raises(InputError, match="Rotor.advance_ratio"):
        build.check_rotor(dataclasses.replace(rc, rotor=dataclasses.replace(rc.rotor, advance_ratio=0.6)))

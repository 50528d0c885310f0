"""The classical systems' stage tables (systems.classical.stage_tables) against their
own A(t) and b_gust(t), and the steady state from tables (periodic.steady.
periodic_steady_state_stages) against the one from callables (periodic_steady_state):
the same scheme, so the same numbers to rounding."""

from dataclasses import replace
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade.systems.build import rotor_case
from jaxblade.casefile import load_case, to_case
from jaxblade.compiled import jitted
from jaxblade.params import Case, Classical, Gust, Sizes
from jaxblade.periodic.steady import (
    periodic_steady_state,
    periodic_steady_state_stages,
    stage_times,
)
from jaxblade.structure.calibrate import default_blade
from jaxblade.systems.classical import stage_tables
from jaxblade.systems.build import bin_aero, classical_system

SIZES = Sizes(n_flap=2, n_torsion=1, n_elements=2, n_quad=32)
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _assembled(case):
    """(classical_system, bin_aero) of the case, each one compiled program (called eagerly,
    their operations compile one by one: most of each test's time)."""
    return jitted(classical_system)(case), jitted(bin_aero)(case)


#: the stage tables, one program for the tests below that share their sizes (64 steps)
_tables = jax.jit(stage_tables)


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(np.asarray(b))))


def _paper(gust_force="u-u0"):
    return Case(blade=default_blade(sizes=SIZES), gust=Gust(n_bins=6), sizes=SIZES,
                classical=Classical(gust_force=gust_force))


def _example(name):
    """An example's blade and stream at the paper case's sizes (SIZES, 6 bins): the
    file's own section, tables and rotor, not its mode count, are what the tables test."""
    case = to_case(load_case(EXAMPLES / name, figure=False))
    return replace(case, gust=replace(case.gust, n_bins=6), sizes=SIZES)


@pytest.mark.slow
@pytest.mark.parametrize("make", [lambda: _paper(), lambda: _paper("u2"), lambda: _example("tapered_blade.toml"),
                                  lambda: _example("rotor_blade.toml")],
                         ids=["paper", "paper-u2", "tapered", "rotor"])
def test_tables_are_the_systems_own_A_and_b(make):
    case = rotor_case(make())
    sys, bins = _assembled(case)
    ts = jnp.array([0.0, 0.37, 0.61]) * sys.T
    A, b = jax.jit(lambda: stage_tables(sys, bins, ts))()
    # the references in one program too (run eagerly, each of their operations compiles alone)
    A_ref, b_ref = jax.jit(lambda: (jax.vmap(lambda bi: jax.vmap(lambda t: sys.A(t, bi.C, bi.omega))(ts))(bins),
                                    jax.vmap(lambda bi: jax.vmap(lambda t: sys.b_gust(t, bi))(ts))(bins)))()
    assert A.shape == A_ref.shape and b.shape == b_ref.shape
    assert _rel(A, A_ref) < 1e-13 and _rel(b, b_ref) < 1e-13


@pytest.mark.slow
@pytest.mark.parametrize("method", ["rk4"])
def test_steady_state_from_tables_is_the_one_from_callables(method):
    case = _paper()
    sys, bins = _assembled(case)
    bi = jax.tree_util.tree_map(lambda x: x[2], bins)
    n = 64
    ref = jax.jit(lambda: periodic_steady_state(lambda t: sys.A(t, bi.C, bi.omega), lambda t: sys.b_gust(t, bi),
                                                bi.omega, sys.T, n, n_out=16, method=method))()
    A, b = _tables(sys, bins, stage_times(0.0, sys.T, n, method))
    new = jax.jit(lambda: periodic_steady_state_stages(A[2], b[2], bi.omega, sys.T, n_out=16, method=method))()
    assert _rel(new.p, ref.p) < 1e-12
    assert _rel(new.multipliers, ref.multipliers) < 1e-12


@pytest.mark.slow
def test_several_frequencies_at_once_are_each_frequency_alone():
    """omega (k,) with A and b shared (the ONERA bins' route: their columns side by side)
    gives each frequency's steady state and multipliers of the one-frequency call, for a
    real A (the real and imaginary parts apart) and a complex one."""
    case = _paper()
    sys, bins = _assembled(case)
    A, b = _tables(sys, bins, stage_times(0.0, sys.T, 64))
    omegas = jnp.asarray(bins.omega)
    for A_i in (A[2], A[2] + 0.05j * A[3]):
        together = jax.jit(lambda: periodic_steady_state_stages(A_i, b[2], omegas, sys.T, n_out=16))()
        alone = jax.jit(jax.vmap(lambda om: periodic_steady_state_stages(A_i, b[2], om, sys.T, n_out=16)))(omegas)
        assert together.p.shape == (omegas.shape[0], 16, A.shape[-1])
        assert _rel(together.p, alone.p) < 1e-13
        assert _rel(together.multipliers, alone.multipliers) < 1e-12
    # the complex products are the callables' scheme too
    b2, b3 = (jax.tree_util.tree_map(lambda x, i=i: x[i], bins) for i in (2, 3))
    ref = jax.jit(lambda: periodic_steady_state(
        lambda t: sys.A(t, b2.C, b2.omega) + 0.05j * sys.A(t, b3.C, b3.omega), lambda t: sys.b_gust(t, b2),
        b2.omega, sys.T, 64, n_out=16))()
    new = jax.jit(lambda: periodic_steady_state_stages(A[2] + 0.05j * A[3], b[2], b2.omega, sys.T, n_out=16))()
    assert _rel(new.p, ref.p) < 1e-12 and _rel(new.multipliers, ref.multipliers) < 1e-12

"""Integrators of the ONERA system: orders of convergence, the exact periodic
discretization against RK4, the lifted blocks against the step recursion, and
structural energy conservation without air."""

from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade.integrate.discretize import discretize_periodic, steps_per_cycle
from jaxblade.periodic.floquet import check_stable, growth_rate, maps_monodromy, multipliers_of_maps
from jaxblade.integrate.lifted import lifted_blocks, lifted_cycles, lifted_outputs, periodic_table
from jaxblade.errors import InputError
from jaxblade.aero.stream import pulsating_stream
from jaxblade.integrate.rk4 import RK4_ORDER, integrate_rk4
from jaxblade.params import Case
from jaxblade.systems.onera import onera_system
from jaxblade.structure.calibrate import default_blade

DT = 1.0 / 800.0


@pytest.fixture(scope="module")
def case():
    return Case(blade=default_blade())


@pytest.fixture(scope="module")
def system(case):
    return onera_system(case)


_disc = jax.jit(discretize_periodic, static_argnums=(3, 4))


@pytest.fixture(scope="module")
def pm(case, system):
    return _disc(system, case.flow, DT, 100, 8)


def _rk4_run(system, flow, dt, n, theta0=0.02):
    """Deterministic RK4 from rest with a constant input theta0 (rad); state at n dt."""
    f = jax.jit(lambda dt_: integrate_rk4(system, lambda t: pulsating_stream(flow, t + jnp.zeros(1)),
                                          lambda t: jnp.full(1, theta0), jnp.zeros((1, 14)), dt_, n)[-1, 0])
    return f(dt)


def test_steps_per_cycle_refuses_a_non_integer_step(case):
    assert steps_per_cycle(case.flow, DT) == 100
    with pytest.raises(InputError, match="dt"):
        steps_per_cycle(case.flow, 1.0 / 777.0)


def test_rk4_order(case, system):
    """Global error of RK4 ~ dt^4: the slope of log error against log dt over
    t = 0.05 s (from rest, constant pitch input, pulsating stream), against RK4 at a
    16x finer step."""
    T_end = 0.05
    ns = [40, 80, 160]
    ref = _rk4_run(system, case.flow, T_end / 2560, 2560)
    errs = [float(jnp.linalg.norm(_rk4_run(system, case.flow, T_end / n, n) - ref)) for n in ns]
    slope = np.polyfit(np.log([T_end / n for n in ns]), np.log(errs), 1)[0]
    assert abs(slope - RK4_ORDER) < 0.3, (slope, errs)


def test_magnus_order_in_substeps(case, system, pm):
    """The per-step Magnus-4 maps converge like h^4 in the substep (error from the
    slow variation of A(t) only); reference: 8 substeps (the default)."""
    maps = {m: _disc(system, case.flow, DT, 100, m) for m in (1, 2, 4)}
    e = [float(jnp.max(jnp.abs(maps[m].Phi - pm.Phi))) for m in (1, 2, 4)]
    slope = np.polyfit(np.log([1.0, 0.5, 0.25]), np.log(e), 1)[0]
    assert 3.6 < slope < 4.6, (slope, e)


def test_exact_discretization_equals_fine_rk4_over_a_cycle(case, system, pm):
    """Forced response over one cycle from rest (constant pitch, first-order hold exact
    for it) by the step maps, against RK4 at 16 and 32 substeps per step: RK4
    converges to it at its own rate (error ratio 2^4), so the maps are the more
    accurate of the three."""
    u = 0.02
    x = jnp.zeros(14)
    for k in range(100):
        x = pm.Phi[k] @ x + (pm.G0[k] + pm.G1[k]) * u
    e16 = float(jnp.linalg.norm(_rk4_run(system, case.flow, DT / 16, 1600, u) - x))
    e32 = float(jnp.linalg.norm(_rk4_run(system, case.flow, DT / 32, 3200, u) - x))
    assert e32 < 1e-6 * float(jnp.linalg.norm(x))
    assert 12.0 < e16 / e32 < 20.0, (e16, e32)


def test_monodromy_is_the_product_of_step_maps(pm):
    Mc = np.eye(14)
    for k in range(100):
        Mc = np.asarray(pm.Phi[k]) @ Mc
    np.testing.assert_allclose(maps_monodromy(pm.Phi), Mc, rtol=1e-12, atol=1e-14 * np.abs(Mc).max())
    T = 100 * float(pm.dt)
    rho = check_stable(multipliers_of_maps(pm.Phi), T)
    assert rho < 1 and growth_rate(rho, T) < 0


def test_lifted_blocks_equal_the_step_recursion(system, pm):
    K = 10
    G = jax.jit(lifted_blocks, static_argnums=(2,))(pm, system.outputs, K)
    rng = np.random.default_rng(0)
    x0 = rng.normal(size=14)
    u = rng.normal(size=101) * 0.01
    x, ys = x0, []
    for k in range(100):
        ys.append(np.asarray(system.outputs) @ x)
        x = np.asarray(pm.Phi[k]) @ x + np.asarray(pm.G0[k]) * u[k] + np.asarray(pm.G1[k]) * u[k + 1]
    xb, yb = x0, []
    for b in range(10):
        z = np.asarray(G[b]) @ np.concatenate([xb, u[b * K: b * K + K + 1]])
        yb.append(z[:40].reshape(K, 4))
        xb = z[40:]
    np.testing.assert_allclose(np.concatenate(yb), np.array(ys), rtol=1e-10, atol=1e-12 * np.abs(ys).max())
    np.testing.assert_allclose(xb, x, rtol=1e-10, atol=1e-12 * np.abs(x).max())


def test_lifted_outputs_sum_to_the_lifted_cycle_sums(system, pm):
    """The per-step outputs of ``lifted_outputs`` (zero before c_settle) summed over
    the cycles are the sums ``lifted_cycles`` carries (same scan, same products)."""
    G = jax.jit(lifted_blocks, static_argnums=(2,))(pm, system.outputs, 10)
    rng = np.random.default_rng(1)
    tab = periodic_table(jnp.asarray(rng.normal(size=(160, 3)) * 0.01), 160 + 11)
    x0 = jnp.zeros((14, 3))
    xa, S1, S2 = lifted_cycles(G, tab, x0, 4, 1, 4)
    xb, Y = lifted_outputs(G, tab, x0, 4, 1, 4)
    assert Y.shape == (4, 400, 3) and np.all(np.asarray(Y[0]) == 0) and np.any(np.asarray(Y[1]) != 0)
    np.testing.assert_array_equal(xa, xb)
    np.testing.assert_allclose(Y.sum(0), S1, rtol=1e-13, atol=1e-15 * float(jnp.max(jnp.abs(S1))))
    np.testing.assert_allclose((Y * Y).sum(0), S2, rtol=1e-13, atol=1e-15 * float(jnp.max(jnp.abs(S2))))


def test_energy_is_conserved_without_air(case):
    """Aerodynamics removed (rho -> 1e-12), no structural damping: the exact step maps
    keep the structural energy 1/2 qdot'M qdot + 1/2 q'K q constant over 10 cycles."""
    c = replace(case, flow=replace(case.flow, rho=1e-12))
    sysm = onera_system(c)
    pmc = _disc(sysm, c.flow, DT, 100, 8)
    lay = sysm.layout
    x = jnp.zeros(14).at[lay.w].set(jnp.array([1e-2, 2e-3, 1e-4])).at[lay.phidot].set(jnp.array([0.3, -0.1]))
    E0 = float(sysm.energy(x))
    Es = []
    for _ in range(10):
        for k in range(100):
            x = pmc.Phi[k] @ x
        Es.append(float(sysm.energy(x)))
    assert np.max(np.abs(np.array(Es) / E0 - 1.0)) < 1e-9


def test_magnus_step_map_of_a_stiff_step_is_finite_and_exact():
    """A stiff step (a lag rate of 1e6 1/s over the step, ||Omega||_1 ~ 1e6: beyond the
    16 squarings of jax.scipy.linalg.expm's default, which return NaN) gives the
    exponential scipy.linalg.expm computes independently; a constant generator makes
    Magnus-4 exact (the commutator is zero)."""
    import scipy.linalg

    from jaxblade.integrate.magnus import magnus4_map_of_stages

    rng = np.random.default_rng(3)
    G = np.diag([-1e6, -3.0, -0.5, -20.0]) + 5.0 * rng.normal(size=(4, 4))
    assert np.isnan(np.asarray(jax.scipy.linalg.expm(jnp.asarray(G)))).any()  # the default's defect
    for Gc in (G, G.astype(complex) - 2j * np.eye(4)):
        M = np.asarray(magnus4_map_of_stages(jnp.stack([jnp.asarray(Gc)] * 2), 1.0))
        np.testing.assert_allclose(M, scipy.linalg.expm(Gc), rtol=1e-9, atol=1e-14)

"""Integrators of the ONERA system: orders of convergence, the exact periodic
discretization against RK4, the lifted blocks against the step recursion, and
structural energy conservation without air."""

from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade.integrate.discretize import PeriodicInputMap, discretize_periodic, steps_per_cycle
from jaxblade.periodic.floquet import check_stable, growth_rate, maps_monodromy, multipliers_of_maps
from jaxblade.integrate.lifted import lifted_blocks, lifted_cycles, lifted_outputs, periodic_table
from jaxblade.errors import InputError
from jaxblade.aero.stream import pulsating_stream
from jaxblade.integrate.rk4 import RK4_ORDER, integrate_rk4
from jaxblade.params import Case
from jaxblade.systems.build import onera_system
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


@pytest.mark.slow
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


@pytest.mark.slow
def test_magnus_order_in_substeps(case, system, pm):
    """The per-step Magnus-4 maps converge like h^4 in the substep (error from the
    slow variation of A(t) only); reference: 8 substeps (the default)."""
    maps = {m: _disc(system, case.flow, DT, 100, m) for m in (1, 2, 4)}
    e = [float(jnp.max(jnp.abs(maps[m].Phi - pm.Phi))) for m in (1, 2, 4)]
    slope = np.polyfit(np.log([1.0, 0.5, 0.25]), np.log(e), 1)[0]
    assert 3.6 < slope < 4.6, (slope, e)


@pytest.mark.slow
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


def test_lifted_blocks_of_several_inputs_equal_the_step_recursion():
    """The same blocks for m inputs a step (a PeriodicInputMap, as the rotationally
    sampled field's NN element upwashes): columns n + i m + l hold input l of step i;
    random maps (n = 5, m = 3, P = 12, K = 4), against the recursion
    x_{k+1} = Phi_k x_k + G0_k u_k + G1_k u_{k+1}."""
    rng = np.random.default_rng(2)
    n, m, P, K = 5, 3, 12, 4
    pm = PeriodicInputMap(Phi=jnp.asarray(rng.normal(size=(P, n, n)) * 0.4), G0=jnp.asarray(rng.normal(size=(P, n, m))),
                          G1=jnp.asarray(rng.normal(size=(P, n, m))), dt=0.01)
    C = rng.normal(size=(2, n))
    G = lifted_blocks(pm, jnp.asarray(C), K)
    assert G.shape == (P // K, 2 * K + n, n + (K + 1) * m)
    x0, u = rng.normal(size=n), rng.normal(size=(P + 1, m))
    x, ys = x0, []
    for k in range(P):
        ys.append(C @ x)
        x = np.asarray(pm.Phi[k]) @ x + np.asarray(pm.G0[k]) @ u[k] + np.asarray(pm.G1[k]) @ u[k + 1]
    xb, yb = x0, []
    for b in range(P // K):
        z = np.asarray(G[b]) @ np.concatenate([xb, u[b * K: b * K + K + 1].ravel()])
        yb.append(z[: 2 * K].reshape(K, 2))
        xb = z[2 * K:]
    np.testing.assert_allclose(np.concatenate(yb), np.array(ys), rtol=1e-12, atol=1e-12 * np.abs(ys).max())
    np.testing.assert_allclose(xb, x, rtol=1e-12, atol=1e-12 * np.abs(x).max())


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


@pytest.mark.slow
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


# ------------------------------------------------------------ stiff step maps (issue 32)

def test_balancing_rescales_by_powers_of_two_and_keeps_the_exponential():
    """A matrix D0 M0 D0^-1 with D0 spanning 1e-6..1e6 (states of very different units):
    balancing gives powers of two (exact rescalings) that bring each index's
    off-diagonal row and column 1-norms within a factor 2 of each other (the rounding of
    the exponent to an integer power of two, after the other indices' updates: 4;
    measured 1.98), and balanced_expm is D0 expm(M0) D0^-1 (scipy, on the well-scaled
    M0) to 1e-13 entrywise (measured 1e-14), where the plain expm's norm-based scaling
    gives NaN."""
    import scipy.linalg

    from jaxblade.integrate.magnus import balanced_expm, balancing

    rng = np.random.default_rng(5)
    M0 = rng.normal(size=(6, 6)) - 2.0 * np.eye(6)
    d0 = 10.0 ** np.array([-6.0, -3.0, 0.0, 2.0, 4.0, 6.0])
    M = d0[:, None] * M0 / d0[None, :]
    d = np.asarray(balancing(jnp.asarray(M)))
    assert np.all(np.frexp(d)[0] == 0.5)  # powers of two
    B = np.abs(M * d[None, :] / d[:, None])
    np.fill_diagonal(B, 0.0)
    assert np.all(np.abs(np.log2(B.sum(axis=0) / B.sum(axis=1))) <= 2.0)
    ref = d0[:, None] * scipy.linalg.expm(M0) / d0[None, :]
    E = np.asarray(balanced_expm(jnp.asarray(M), jnp.asarray(d)))
    np.testing.assert_allclose(E, ref, rtol=1e-13, atol=0)
    assert np.isnan(np.asarray(jax.scipy.linalg.expm(jnp.asarray(M)))).any()


def test_magnus_substeps_keep_the_substep_rate_bounded():
    """The substeps of a step: 8 for every step within the Nyquist limit of the model
    (dt omega <= pi: every Monte Carlo run keeps its maps), else the fewest
    power-of-two multiple of 8 with h omega <= H_MAGNUS."""
    from jaxblade.integrate.discretize import H_MAGNUS, MAGNUS_SUBSTEPS, magnus_substeps

    assert magnus_substeps(DT, np.pi / DT) == MAGNUS_SUBSTEPS
    for rate in (1e4, 2.4e5, 1.5e6, 1.5e7, 3e8):
        n = magnus_substeps(DT, rate)
        assert n % MAGNUS_SUBSTEPS == 0 and (n // MAGNUS_SUBSTEPS) & (n // MAGNUS_SUBSTEPS - 1) == 0
        assert DT / n * rate <= H_MAGNUS < DT / (n // 2) * rate


def _radau_step_map(system, flow, dt):
    """Phi, G0, G1 of one step [0, dt] of qdot = A q + B u, u linear from u0 to u1 (the
    augmented system of integrate/discretize.py's docstring), by scipy's Radau IIA: an
    independent stiff integrator, not a Magnus exponential."""
    from scipy.integrate import solve_ivp

    n = system.layout.n
    m = n + 3
    AB = jax.jit(lambda t: system.AB(*pulsating_stream(flow, t)))

    def gen(t):
        A, B = (np.asarray(a) for a in AB(t))
        G = np.zeros((m, m))
        G[:n, :n], G[:n, n] = A, B
        G[n, n + 1], G[n, n + 2] = -1.0 / dt, 1.0 / dt
        return G

    sol = solve_ivp(lambda t, y: (gen(t) @ y.reshape(m, m)).ravel(), (0.0, dt), np.eye(m).ravel(),
                    method="Radau", rtol=1e-9, atol=1e-12, jac=lambda t, y: np.kron(gen(t), np.eye(m)))
    E = sol.y[:, -1].reshape(m, m)
    return E[:n, :n], E[:n, n] + E[:n, n + 1], E[:n, n + 2]


@pytest.mark.slow
@pytest.mark.parametrize("lam, mu", [(2e3, 0.3), (2e4, 0.3), (2e4, 0.0)])
def test_stiff_step_maps_are_finite_and_right(lam, mu):
    """A stiff ONERA lag (lambda U/b up to 1.5e7 1/s, dt omega up to 1.9e4 at 1/800 s):
    with the substeps chosen from the rate the step map is finite and agrees with an
    independent stiff integrator to 1e-8 (measured 1e-12 to 3e-10, the last the Magnus
    error at H_MAGNUS; unbalanced substep exponentials were 4e-6 off in Gamma_0 at
    lambda = 2e4, mu = 0); the fixed 8 substeps were NaN (expm's 16 squarings) or wrong
    by > 1 %. Slow (about a minute each on 2 shared cores): the
    stiffness is the point, so the Radau reference takes thousands of steps and the
    map 4096 to 65536 substeps."""
    from jaxblade.integrate.discretize import MAGNUS_SUBSTEPS, magnus_substeps
    from jaxblade.integrate.timegrid import highest_frequency_hz

    case = Case(blade=default_blade())
    case = replace(case, onera=replace(case.onera, lam=lam), flow=replace(case.flow, mu=mu))
    system = onera_system(case)
    sub = magnus_substeps(DT, 2.0 * np.pi * highest_frequency_hz(case)[0])
    assert sub > MAGNUS_SUBSTEPS
    ref = _radau_step_map(system, case.flow, DT)

    def err(pm):
        return max(float(np.max(np.abs(np.asarray(a)[0] - r)) / np.max(np.abs(r))) for a, r in
                   zip((pm.Phi, pm.G0, pm.G1), ref))

    assert err(_disc(system, case.flow, DT, 1, sub)) < 1e-8
    old = err(_disc(system, case.flow, DT, 1, MAGNUS_SUBSTEPS))
    assert not old < 1e-2, old  # NaN or far off: what the fixed count gave


def test_a_step_map_with_nan_or_overflow_is_refused_by_name():
    """check_finite_map: a NaN and an overflow each an InputError naming the setting,
    telling which; check_stable: NaN multipliers are not called an overflow or an
    instability (an infinite one is unstable)."""
    from jaxblade.errors import UnstableSystemError
    from jaxblade.integrate.discretize import PeriodicMap, check_finite_map

    ok = np.eye(3)[None].repeat(2, 0)
    g = np.zeros((2, 3))
    check_finite_map(PeriodicMap(Phi=ok, G0=g, G1=g, dt=DT), what="w", name="dt", value=DT, remedy="r")
    for bad, word in ((np.nan, "NaN"), (np.inf, "overflow")):
        Phi = ok.copy()
        Phi[1, 0, 2] = bad
        with pytest.raises(InputError) as e:
            check_finite_map(PeriodicMap(Phi=Phi, G0=g, G1=g, dt=DT), what="onera-mc's map", name="Onera.lam",
                             value=2e4, remedy="a smaller lambda")
        msg = str(e.value)
        assert e.value.name == "Onera.lam" and word in msg and "onera-mc" in msg and "a smaller lambda" in msg
        assert ("overflow" in msg) == (word == "overflow") or "not an overflow" in msg
    with pytest.raises(InputError) as e:
        check_stable(np.array([np.nan, 0.5]), 0.125, "the ONERA system", setting=("dt", DT))
    assert e.value.name == "dt" and "NaN" in str(e.value) and "not an overflow" in str(e.value)
    with pytest.raises(UnstableSystemError, match="overflows"):
        check_stable(np.array([np.inf, 0.5]), 0.125)

"""The lifted-block Monte Carlo kernel (jaxblade.mc.fastmc): the same numbers as a
step-by-step run of the exact maps, as the solver (jaxblade.mc.driver), whatever
the chunking; zero input gives zero response. Small sizes: an 8-state blade, 1 s."""

from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxblade  # noqa: F401
from jaxblade.mc import fastmc
from jaxblade.errors import InputError
from jaxblade.params import Case, Gust, Sizes
from jaxblade.structure.calibrate import default_blade

SIZES = Sizes(n_flap=2, n_torsion=1, n_elements=2)
DT = 1.0 / 800.0


@pytest.fixture(scope="module")
def case():
    return Case(blade=default_blade(sizes=SIZES), sizes=SIZES)


@pytest.fixture(scope="module")
def plan(case):
    return fastmc.plan_lifted(case, dt=DT, duration_s=1.0, transient_cycles=2)


def test_lifted_equals_step_by_step(case, plan):
    """Blocks of K steps reproduce x_{k+1} = Phi_k x_k + G0_k u_k + G1_k u_{k+1},
    y_k = C x_k (rounding only: the lifted map is a re-association of the same
    products)."""
    from jaxblade.integrate.discretize import discretize_periodic
    from jaxblade.systems.onera import onera_system

    system = onera_system(case)
    pm = jax.jit(discretize_periodic, static_argnums=(2, 3))(system, case.flow, DT, plan.P)
    key = jax.random.PRNGKey(5)
    r = jnp.arange(6, dtype=jnp.uint32)
    got = fastmc.chunk_sums(plan, key, r)
    u = fastmc._table(plan, key, r)  # (L, C)
    P, p = plan.P, plan.period

    def step(carry, k):
        x, s1, s2 = carry
        kc = k % P
        y = system.outputs @ x
        on = (k >= plan.skip * P).astype(x.dtype)
        s1 = s1.at[kc].add(on * y.sum(-1))
        s2 = s2.at[kc].add(on * (y * y).sum(-1))
        x = pm.Phi[kc] @ x + pm.G0[kc][:, None] * u[k % p] + pm.G1[kc][:, None] * u[(k + 1) % p]
        return (x, s1, s2), None

    z = jnp.zeros((P, 4))
    (x, s1, s2), _ = jax.lax.scan(step, (jnp.zeros((plan.n, 6)), z, z), jnp.arange(plan.n_steps))
    for a, b in ((got["s1"], s1), (got["s2"], s2)):
        a, b = np.asarray(a), np.asarray(b)
        scale = np.max(np.abs(b), axis=0)
        assert np.all(scale > 0)
        assert np.max(np.abs(a - b) / scale) < 1e-11


def test_same_variance_as_the_solver(case, plan):
    """Same realizations, same transient: the solver's estimate to rounding (its
    table is an inverse FFT, ours a GEMM of the same sum)."""
    from jaxblade.mc.driver import onera_mc_variance

    ref = onera_mc_variance(case, realizations=10, seed=1, dt=DT, duration=1.0, settle_time=2 * plan.P * DT)
    got = fastmc.fast_variance(case, 10, seed=1, plan=plan, chunk=4)
    assert ref.info["settle_cycles"] == plan.skip
    np.testing.assert_allclose(got.psi_over_pi, ref.psi_over_pi, atol=1e-12)
    for f in ("var_w", "var_phi", "var_wdot", "var_phidot", "stderr_var_w", "stderr_var_phi"):
        a, b = getattr(got, f), getattr(ref, f)
        assert np.max(np.abs(a - b)) / np.max(np.abs(b)) < 1e-9, f


def test_chunking_changes_only_rounding(case, plan):
    a = fastmc.fast_variance(case, 14, seed=2, plan=plan, chunk=4)   # 4 chunks, the last padded
    b = fastmc.fast_variance(case, 14, seed=2, plan=plan, chunk=14)
    for f in ("var_w", "var_phi", "stderr_var_w", "mean_w"):
        x, y = getattr(a, f), getattr(b, f)
        assert np.max(np.abs(x - y)) <= 1e-12 * np.max(np.abs(y)) + 1e-300, f
    assert a.info["n_realizations"] == 14


def test_no_input_no_response(case):
    quiet = replace(case, gust=Gust(alpha_psd=0.0))
    pl = fastmc.plan_lifted(quiet, dt=DT, duration_s=0.5, transient_cycles=1)
    r = fastmc.fast_variance(quiet, 4, plan=pl)
    assert np.all(r.var_w == 0) and np.all(r.var_phi == 0) and np.all(r.mean_w == 0)


def test_variance_scales_with_psd(case, plan):
    """Linear system: four times the PSD gives four times the variance (same phases)."""
    a = fastmc.fast_variance(case, 6, seed=4, plan=plan)
    loud = replace(case, gust=Gust(alpha_psd=4.0 * case.gust.alpha_psd))
    pl4 = fastmc.plan_lifted(loud, dt=DT, duration_s=1.0, transient_cycles=2)
    b = fastmc.fast_variance(loud, 6, seed=4, plan=pl4)
    np.testing.assert_allclose(b.var_w, 4.0 * a.var_w, rtol=1e-10)


def test_record_period():
    assert fastmc.record_period([0.5, 1.5, 39.5], DT) == 1600
    assert fastmc.record_period([1.0, 2.0], DT) == 800
    assert fastmc.record_period([np.pi], DT) is None


def test_bad_input(case):
    with pytest.raises(InputError):
        fastmc.plan_lifted(case, dt=1.0 / 801.0)  # does not divide the period
    with pytest.raises(InputError):
        fastmc.plan_lifted(case, duration_s=0.5, transient_cycles=4)  # 4 cycles only
    with pytest.raises(InputError):
        fastmc.plan_lifted(replace(case, gust=Gust(u_eta_rms_ratio=0.02)))
    with pytest.raises(InputError):
        fastmc.plan_lifted(case, block=7)
    with pytest.raises(InputError):
        fastmc.fast_variance(case, 0)


def test_superposition_gives_the_time_stepped_estimate(case, plan):
    """Linear from rest: every realization is H [a_r; 1], so the superposed sums are
    the time-stepped ensemble's to rounding (mean, variance, the rates' variances);
    the batch-means standard error estimates the same quantity as the
    per-realization one (equal in expectation; here within a factor 2 at 24
    realizations in 8 groups)."""
    a = fastmc.fast_variance(case, 24, seed=6, plan=plan, chunk=8)
    b = fastmc.superposed_variance(case, 24, seed=6, plan=plan, groups=8)
    for f in ("var_w", "var_phi", "var_wdot", "var_phidot", "mean_w", "mean_phi"):
        x, y = getattr(b, f), getattr(a, f)
        assert np.max(np.abs(x - y)) <= 1e-11 * np.max(np.abs(y)) + 1e-300, f
    ratio = np.median(b.stderr_var_w / a.stderr_var_w)
    assert 0.5 < ratio < 2.0


def test_superposition_with_theta0(case):
    """theta0 enters as one more deterministic run: the periodic mean matches."""
    c3 = replace(case, flow=replace(case.flow, theta0=np.deg2rad(3.0)))
    pl = fastmc.plan_lifted(c3, dt=DT, duration_s=1.0, transient_cycles=2)
    a = fastmc.fast_variance(c3, 8, seed=7, plan=pl)
    b = fastmc.superposed_variance(c3, 8, seed=7, plan=pl, groups=4)
    assert np.max(np.abs(a.mean_w)) > 0
    np.testing.assert_allclose(b.mean_w, a.mean_w, rtol=1e-11, atol=1e-14 * np.max(np.abs(a.mean_w)))
    np.testing.assert_allclose(b.var_w, a.var_w, rtol=1e-9, atol=1e-12 * np.max(a.var_w))
    with pytest.raises(InputError):
        fastmc.superposed_variance(c3, 8, plan=pl, groups=3)

"""The closed-form dof-mass inverse of the ONERA system (``systems.resolvent.MassResolvent``):
the fast right-hand side against the per-realization solve, the fallback, and the
u_eta != 0 Monte Carlo unchanged by it."""

from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxblade as jb
from jaxblade.compiled import jitted
from jaxblade.errors import InputError
from jaxblade.mc import driver as montecarlo
from jaxblade.mc import kernel as mc_kernel
from jaxblade.params import Case, Gust, Rotor, Sizes
from jaxblade.systems.build import onera_system, rotor_case
from jaxblade.systems.onera import forward_flight_system
from jaxblade.systems.resolvent import MAX_EIGVEC_COND, mass_resolvent, with_mass_resolvent
from jaxblade.structure.calibrate import default_blade

U0 = 23.0
# U = 0 (no apparent mass) up to 5 u0
SPEEDS = np.array([0.0, 1.0, 0.5 * U0, 0.9 * U0, U0, 1.1 * U0, 2 * U0, 3 * U0, 5 * U0])


def _compare(system, fast, rtol=1e-12, seed=0):
    """Largest difference of fast.rhs from system.rhs_solve over SPEEDS, relative to
    each row's largest component; asserted below rtol and returned."""
    n = system.layout.n
    B = SPEEDS.size
    kx, ku, kd = jax.random.split(jax.random.PRNGKey(seed), 3)
    x = jax.random.normal(kx, (B, n))
    u = 0.1 * jax.random.normal(ku, (B,))
    Ud = 300.0 * jax.random.normal(kd, (B,))
    U = jnp.asarray(SPEEDS)
    ref = np.asarray(system.rhs_solve(x, u, U, Ud))
    got = np.asarray(fast.rhs(x, u, U, Ud))
    rel = np.max(np.abs(got - ref) / np.max(np.abs(ref), axis=1, keepdims=True))
    assert rel < rtol, rel
    return rel


@pytest.fixture(scope="module")
def system():
    return onera_system(Case(blade=default_blade()))


@pytest.mark.slow
@pytest.mark.parametrize("sizes", [Sizes(), Sizes(n_flap=5, n_torsion=5, n_elements=10)],
                         ids=["3+2,NN=4", "5+5,NN=10"])
def test_fast_rhs_equals_solve(sizes):
    s = onera_system(Case(blade=default_blade(), sizes=sizes))
    fast = with_mass_resolvent(s)
    assert fast.resolvent is not None and not jnp.iscomplexobj(fast.resolvent.lam)
    _compare(s, fast)


def test_apparent_mass_eigenvalues_make_no_singular_speed(system):
    """The apparent mass adds mass: the eigenvalues of C are negative, so
    1 - U^2 lam never vanishes (Mdof(U) is regular at every speed)."""
    lam = np.asarray(mass_resolvent(system).lam)
    assert np.all(lam < 0)


def _with_acceleration_block(system, M, T):
    """``system`` with mass M and the U^2 flap-acceleration block set so that
    M^-1 Ja2 = T (nd, nf): C is T's first nf rows."""
    lay = system.layout
    n, nf, nd = lay.n, lay.n_flap, lay.n_flap + lay.n_torsion
    J2 = system.J2.at[:nd, n: n + nf].set(jnp.asarray(M @ T))
    return replace(system, M=jnp.asarray(M), J2=J2)


def _exact_mass(system):
    """A diagonal mass of powers of two near the system's own (inverted exactly)."""
    d = np.diag(np.asarray(system.M))
    return np.diag(2.0 ** np.round(np.log2(d)))


def test_complex_eigenvalues_are_handled(system):
    """C with a complex pair: the resolvent is complex and its rhs (the real part)
    still equals the solve."""
    M = _exact_mass(system)
    nf = system.layout.n_flap
    T = np.linalg.solve(M, np.asarray(system.J2)[: M.shape[0], system.layout.n: system.layout.n + nf])
    T[:2, :2] = [[-5e-5, 2e-5], [-2e-5, -5e-5]]
    s = _with_acceleration_block(system, M, T)
    res = mass_resolvent(s)
    assert res is not None and jnp.iscomplexobj(res.lam)
    assert np.max(np.abs(np.asarray(res.lam).imag)) > 1e-5
    _compare(s, replace(s, resolvent=res))


@pytest.mark.slow
def test_defective_C_falls_back_to_the_solve(system):
    """C with a Jordan block (exactly: M is inverted exactly): its eigenvector matrix
    is singular to working precision, so no resolvent is made and rhs solves."""
    M = _exact_mass(system)
    lay = system.layout
    nf, nd = lay.n_flap, lay.n_flap + lay.n_torsion
    T = np.zeros((nd, nf))
    T[:nf, :nf] = np.diag([-4e-5, -4e-5, -6e-5])
    T[0, 1] = 1e-5
    T[nf:] = 1e-6
    s = _with_acceleration_block(system, M, T)
    assert mass_resolvent(s) is None
    fb = with_mass_resolvent(s)
    assert fb.resolvent is None
    x = jnp.ones((3, lay.n))
    args = (x, jnp.zeros(3), jnp.array([10.0, 23.0, 40.0]), jnp.zeros(3))
    np.testing.assert_array_equal(fb.rhs(*args), s.rhs_solve(*args))


def test_fallback_switch(system):
    """The switch itself: cond(X) >= 1 always, so max_cond = 1 refuses any C, and the
    default bound accepts the blade's (cond(X) about 1.2)."""
    assert MAX_EIGVEC_COND == 1e8
    assert mass_resolvent(system, max_cond=1.0) is None
    assert with_mass_resolvent(system, max_cond=1.0).resolvent is None
    assert mass_resolvent(system) is not None


def test_needs_concrete_arrays(system):
    with pytest.raises(InputError, match="concrete"):
        jax.jit(lambda s: mass_resolvent(s).W)(system)


@pytest.mark.slow
def test_u_eta_monte_carlo_unchanged():
    """The u_eta != 0 variance with the closed-form mass equals the per-stage solve's
    (same seed and realizations) to rounding."""
    case = Case(blade=default_blade(), gust=Gust(u_eta_rms_ratio=0.04))
    kw = dict(realizations=2, chunk=2, seed=5, duration=0.5, settle_time=0.25)
    fast = montecarlo.onera_mc_variance(case, **kw)
    mp = pytest.MonkeyPatch()
    try:
        mp.setattr(mc_kernel, "with_mass_resolvent", lambda s, *a, **k: s)
        slow = montecarlo.onera_mc_variance(case, **kw)
    finally:
        mp.undo()
    for f in ("var_w", "var_phi", "var_wdot", "var_phidot", "mean_w", "mean_phi"):
        a, b = getattr(fast, f), getattr(slow, f)
        assert np.all(np.isfinite(a)) and np.max(np.abs(a)) > 0
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-10 * np.max(np.abs(b)), err_msg=f)


@pytest.mark.slow
def test_force_rate_by_the_resolvent_is_the_solve():
    """OneraSystem.force_rate (the dof mass's inverse of extra generalized forces,
    the stall loads' path): the closed form equals the per-realization solve to
    1e-12 relative at every speed, is zero off the acceleration rows, and is the
    solve of (M - U^2 Ma) qdd = f (an independent numpy solve at one speed)."""
    sizes = Sizes(n_flap=2, n_torsion=1, n_elements=2)
    system = onera_system(Case(blade=default_blade(sizes=sizes), sizes=sizes))
    fast = with_mass_resolvent(system)
    assert fast.resolvent is not None
    lay = system.layout
    nd = lay.n_flap + lay.n_torsion
    f = jax.random.normal(jax.random.PRNGKey(7), (SPEEDS.size, nd))
    U = jnp.asarray(SPEEDS)
    ref, got = np.asarray(system.force_rate(f, U)), np.asarray(fast.force_rate(f, U))
    assert np.max(np.abs(got - ref)) <= 1e-12 * np.max(np.abs(ref))
    acc = np.r_[np.arange(lay.wdot.start, lay.wdot.stop), np.arange(lay.phidot.start, lay.phidot.stop)]
    off = np.setdiff1d(np.arange(lay.n), acc)
    assert np.all(ref[:, off] == 0.0) and np.all(got[:, off] == 0.0)
    n, nf = lay.n, lay.n_flap
    i = 4  # U = u0
    Mdof = np.asarray(system.M).copy()
    Mdof[:, :nf] -= np.asarray(system.J0 + SPEEDS[i] ** 2 * system.J2)[:nd, n: n + nf]
    np.testing.assert_allclose(ref[i, acc], np.linalg.solve(Mdof, np.asarray(f[i])), rtol=1e-12)


@pytest.mark.slow
def test_forward_flight_system_refused_by_the_u2_paths():
    """A forward-flight system's rate has a Udot term (J4) and the reversed-flow
    correction, which the U^2-only paths (mass_resolvent, rhs_solve, force_rate) would
    drop: each refuses it by name, and its own path (AB) still answers. (The assembly
    and AB compiled once each: op by op they took about 30 s on 2 cores.)"""
    c = jb.default_case(n_flap=1, n_torsion=1, n_elements=2)
    rc = rotor_case(replace(c, rotor=Rotor(speed=30.0, hub_radius=0.1, advance_ratio=0.2)))
    s = jitted(forward_flight_system)(rc)
    assert s.J4 is not None
    n = s.layout.n
    args = (jnp.ones((2, n)), jnp.zeros(2), jnp.array([10.0, 23.0]), jnp.array([1.0, -1.0]))
    with pytest.raises(InputError, match="mass_resolvent: system = 'a forward-flight"):
        mass_resolvent(s)
    with pytest.raises(InputError, match="rhs_solve / force_rate: system = 'a forward-flight"):
        s.rhs_solve(*args)
    with pytest.raises(InputError, match="force_rate"):
        s.force_rate(jnp.ones((2, 2)), args[2])
    A = jax.jit(lambda s: s.AB(10.0, 1.0)[0])(s)
    assert np.all(np.isfinite(np.asarray(A)))

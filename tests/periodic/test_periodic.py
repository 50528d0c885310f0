"""Periodic linear-system tools: order of the step maps, the exact steady state against
the response from rest, and the stability check (jaxblade.periodic)."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade.errors import InputError, UnstableSystemError
from jaxblade.periodic.floquet import check_stable, monodromy, periodic_start
from jaxblade.periodic.steady import periodic_steady_state, response_from_rest

OM = 2 * math.pi * 8.0
T = 2 * math.pi / OM
W0 = 2 * math.pi * 10.0


def _mathieu(zeta):
    """Damped Mathieu oscillator with a periodic forcing amplitude."""
    def A_fn(t):
        k = W0**2 * (1 + 0.2 * jnp.sin(OM * t))
        return jnp.array([[0.0, 1.0], [-k, -2 * zeta * W0 * (1 + 0.1 * jnp.cos(OM * t))]])

    def b_fn(t):
        return jnp.array([0.0, 1.0 + 0.3 * jnp.sin(OM * t)], complex)

    return A_fn, b_fn


@pytest.mark.slow
@pytest.mark.parametrize("method", ["rk4", "magnus4"])
def test_steady_state_is_fourth_order(method):
    A_fn, b_fn = _mathieu(0.02)
    om = 2 * math.pi * 13.5
    f = lambda n: np.asarray(periodic_steady_state(A_fn, b_fn, om, T, n, n_out=4, method=method).p)  # noqa: E731
    ref = f(1600)
    errs = [np.max(np.abs(f(n) - ref)) for n in (80, 160, 320)]
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(rates > 3.7) and np.all(rates < 4.5), rates


@pytest.mark.slow
def test_steady_state_is_periodic_and_solves_the_ode():
    """p(t0 + T) = p(t0), and x = Re[p e^{i w t}] satisfies xdot = A x + Re[b e^{i w t}]
    (checked by a centred difference of the dense output)."""
    A_fn, b_fn = _mathieu(0.05)
    om = 2 * math.pi * 3.0
    n = 800
    ss = periodic_steady_state(A_fn, b_fn, om, T, n, method="magnus4")
    p = np.asarray(ss.p)
    t = np.arange(n) * T / n
    z = p * np.exp(1j * om * t)[:, None]
    h = T / n
    zdot = (z[2:] - z[:-2]) / (2 * h)
    rhs = np.stack([np.asarray(A_fn(tt)) @ zz + np.asarray(b_fn(tt)) * np.exp(1j * om * tt)
                    for tt, zz in zip(t[1:-1], z[1:-1])])
    # centred difference error ~ h^2 |z'''| / 6
    assert np.max(np.abs(zdot - rhs)) < 2e-3 * np.max(np.abs(rhs))


@pytest.mark.slow
def test_response_from_rest_agrees_with_the_exact_steady_state():
    A_fn, b_fn = _mathieu(0.01)
    om = 2 * math.pi * 11.0
    ss = periodic_steady_state(A_fn, b_fn, om, T, 400, n_out=16)
    r = jax.jit(lambda: response_from_rest(A_fn, b_fn, om, T, 400, n_out=16, tol=1e-10))()
    assert bool(r["settled"])
    # lightly damped (zeta = 0.01): the transient needs many cycles; the judged
    # settling must not stop early
    rho = float(np.max(np.abs(np.asarray(ss.multipliers))))
    assert int(r["cycles"]) > math.log(1e-8) / math.log(rho)
    # same RK4 steps: agreement to the RK4 error of the real-time integration (~1e-7)
    np.testing.assert_allclose(np.abs(np.asarray(r["p"])), np.abs(np.asarray(ss.p)), rtol=0,
                               atol=1e-6 * np.max(np.abs(np.asarray(ss.p))))


def test_floquet_multipliers_of_a_constant_system_are_exponentials():
    lam = np.array([-1.0 + 5j, -1.0 - 5j])
    A = jnp.array([[-1.0, 5.0], [-5.0, -1.0]])
    M = monodromy(lambda t: A, T, 200, "magnus4")
    rho = np.sort_complex(np.linalg.eigvals(np.asarray(M)))
    np.testing.assert_allclose(rho, np.sort_complex(np.exp(lam * T)), rtol=1e-12)


def test_periodic_start_is_the_closed_form_periodic_solution():
    """z' = A z + b e^{i omega t} with a constant diagonal A: from rest z(T) = (e^{i omega T} - e^{a T})
    b / (i omega - a), and the periodic solution starts at b / (i omega - a); omega = 0 (lam
    None, a T-periodic solution) starts at -b / a."""
    a = np.array([-3.0, -0.5 + 0.0j, -7.0])
    b = np.array([1.0, 2.0 - 1.0j, -0.5])
    mono = jnp.diag(jnp.exp(a * T))
    for om in (2 * math.pi * 13.5, -2 * math.pi * 4.0):
        z_T = (np.exp(1j * om * T) - np.exp(a * T)) * b / (1j * om - a)
        z0 = periodic_start(mono, jnp.asarray(z_T)[None], jnp.exp(1j * om * T)[None])[0]
        np.testing.assert_allclose(np.asarray(z0), b / (1j * om - a), rtol=1e-12)
    z0 = periodic_start(mono, jnp.asarray((np.exp(a * T) - 1.0) * b / a))
    np.testing.assert_allclose(np.asarray(z0), -b / a, rtol=1e-12)


def test_unstable_system_is_refused_with_its_multiplier():
    A_fn, _ = _mathieu(-0.01)  # negative damping
    M = monodromy(A_fn, T, 400)
    rho = np.linalg.eigvals(np.asarray(M))
    with pytest.raises(UnstableSystemError) as ei:
        check_stable(rho, T, "test")
    assert abs(ei.value.multiplier) > 1
    assert ei.value.growth_rate == pytest.approx(math.log(abs(ei.value.multiplier)) / T)
    # the growth rate of negative damping zeta W0 (Mathieu modulation aside)
    assert ei.value.growth_rate == pytest.approx(0.01 * W0, rel=0.3)


def test_multipliers_never_computed_are_refused():
    # a monodromy matrix is invertible: all-zero multipliers were not computed
    with pytest.raises(InputError) as ei:
        check_stable(np.zeros(4, complex), T, "test")
    assert ei.value.name == "multipliers" and ei.value.where == "test"

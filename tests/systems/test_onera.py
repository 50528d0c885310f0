"""The ONERA state space (docs/model.md sections 6 and 8; the paper's Eq. 17)."""

from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade.aero.onera import onera_circulation_rate, onera_loads
from jaxblade.compiled import jitted
from jaxblade.params import Case, Onera, Sizes
from jaxblade.systems.onera import StateLayout, assemble_onera, load_jacobian
from jaxblade.systems.build import onera_system
from jaxblade.systems.strip import blade_strip, element_projections, typical_section
from jaxblade.structure.calibrate import default_blade
from jaxblade.structure.galerkin import natural_frequencies
from jaxblade.structure.shapes import flap_roots


@pytest.fixture(scope="module")
def case():
    return Case(blade=default_blade())


# The system and its functions compiled, one program each for the file (the same shapes
# throughout): op by op each call compiled its operations anew.
_AB = jax.jit(lambda s, U, Ud: s.AB(U, Ud))
_jacobian = jax.jit(lambda s, U, Ud: s.jacobian(U, Ud))
_load_jacobian = jax.jit(lambda c, U, Ud: load_jacobian(blade_strip(c), c.onera, c.flow.u0, U, Ud))


@pytest.fixture(scope="module")
def system(case):
    return jitted(onera_system)(case)


@pytest.mark.slow
def test_layout_and_size(system):
    lay = system.layout
    assert lay.n == 14 == Sizes().n_state
    idx = np.concatenate([np.arange(14)[s] for s in (lay.wdot, lay.w, lay.phidot, lay.phi, lay.gamma)])
    assert np.array_equal(idx, np.arange(14))


@pytest.mark.slow
def test_monomial_decomposition_is_exact(case, system):
    """J(U, Udot) = J0 + U J1 + U^2 J2 + U Udot J3 reproduces the aero functions at
    any (U, Udot): the loads are linear in these monomials."""
    rng = np.random.default_rng(1)
    for U, Ud in rng.uniform([5.0, -300.0], [40.0, 300.0], size=(3, 2)):
        direct = _load_jacobian(case, U, Ud)
        np.testing.assert_allclose(_jacobian(system, U, Ud), direct, rtol=1e-12,
                                   atol=1e-12 * float(jnp.max(jnp.abs(direct))))


@pytest.mark.slow
def test_AB_solves_the_descriptor_form(system):
    Mhat, Khat, Fhat = jax.jit(lambda s: s.matrices(25.0, 40.0))(system)
    A, B = _AB(system, 25.0, 40.0)
    np.testing.assert_allclose(Mhat @ A, Khat, atol=1e-9 * float(jnp.max(jnp.abs(Khat))))
    np.testing.assert_allclose(Mhat @ B, Fhat, atol=1e-9 * float(jnp.max(jnp.abs(Fhat))))


@pytest.mark.slow
def test_fast_rhs_equals_AB(system):
    key = jax.random.PRNGKey(3)
    x = jax.random.normal(key, (4, 14))
    U = jnp.array([18.0, 23.0, 27.0, 30.0])
    Ud = jnp.array([-200.0, 0.0, 50.0, 300.0])
    u = jnp.array([0.05, -0.02, 0.0, 0.1])
    r = jax.jit(lambda s: s.rhs(x, u, U, Ud))(system)
    for i in range(4):
        A, B = _AB(system, U[i], Ud[i])
        ref = A @ x[i] + B * u[i]
        np.testing.assert_allclose(r[i], ref, rtol=1e-11, atol=1e-11 * float(jnp.max(jnp.abs(ref))))


def test_steady_circulation(system, case):
    """Gamma = a0 U alpha is the steady state of the circulation equation (steady lift
    rho b U^2 a0 alpha): with the blade at rest and alpha = u, Gammadot = 0."""
    U, u = 23.0, 0.03
    lay = system.layout
    x = jnp.zeros(14).at[lay.gamma].set(case.onera.a0 * U * u)
    A, B = _AB(system, U, 0.0)
    np.testing.assert_allclose((A @ x + B * u)[lay.gamma], 0.0, atol=1e-12 * case.onera.a0 * U * u * 1e3)


@pytest.mark.slow
def test_apparent_mass_reduces_to_classical(case):
    """With s = pi and U = u0 the flap-acceleration terms are the classical
    -pi rho b^2 wddot (lift) and -pi rho b^3 a wddot (moment) (docs/model.md section 6)."""
    c = replace(case, onera=Onera(s=np.pi))
    sysm = jitted(onera_system)(c)
    lay, nf = sysm.layout, c.sizes.n_flap
    n, nd = lay.n, c.sizes.n_dof
    u0 = c.flow.u0
    Ja = np.asarray(_jacobian(sysm, u0, 0.0))[:nd, n:n + nf]
    psi_m, th_m, P_psi, P_th = (np.asarray(v) for v in element_projections(c.blade, c.sizes))
    R, b, a, rho = c.blade.R, c.blade.b, c.blade.a, c.flow.rho
    ref_w = -np.pi * rho * b**2 * R**3 * P_psi.T @ psi_m
    ref_p = -np.pi * rho * b**3 * a * R**2 * P_th.T @ psi_m
    np.testing.assert_allclose(Ja[:nf], ref_w, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(Ja[nf:], ref_p, rtol=1e-12, atol=1e-15)


def test_element_projection_converges_to_exact_integral(case):
    """Summed over the elements, the projections are int_0^1 psi_j (exact:
    2 sigma_j / lambda_j for the clamped-free beam) to quadrature accuracy."""
    _, _, P_psi, _ = element_projections(case.blade, case.sizes)
    lam = flap_roots(3)
    sig = (np.sinh(lam) - np.sin(lam)) / (np.cosh(lam) + np.cos(lam))
    np.testing.assert_allclose(np.asarray(P_psi).sum(axis=0), 2 * sig / lam, rtol=1e-12)


@pytest.mark.slow
def test_no_air_gives_structural_frequencies(case):
    """With (almost) no air the dof eigenvalues of A are +-i omega of the structure."""
    c = replace(case, flow=replace(case.flow, rho=1e-12))
    A, _ = _AB(jitted(onera_system)(c), 23.0, 0.0)
    ev = np.linalg.eigvals(np.asarray(A))
    osc = np.sort(np.abs(ev.imag[ev.imag > 1.0])) / (2 * np.pi)
    f, _ = jitted(natural_frequencies)(c.blade, c.sizes)
    np.testing.assert_allclose(osc, np.sort(np.asarray(f)), rtol=1e-8)


@pytest.mark.slow
def test_differentiable_in_physical_parameters(case):
    """d(trace A)/d(e) and d/d(lam) by jax.grad agree with central differences."""
    @jax.jit  # one program (and its gradient), not one compile per operation
    def tr(e, lam):
        c = replace(case, blade=replace(case.blade, e=e), onera=replace(case.onera, lam=lam))
        A, B = onera_system(c).AB(23.0, 10.0)
        return jnp.trace(A) + jnp.sum(B) * 1e-3

    e0, l0 = float(case.blade.e), 0.15
    g = jax.grad(tr, argnums=(0, 1))(e0, l0)
    he, hl = 1e-6, 1e-6
    fd_e = (tr(e0 + he, l0) - tr(e0 - he, l0)) / (2 * he)
    fd_l = (tr(e0, l0 + hl) - tr(e0, l0 - hl)) / (2 * hl)
    np.testing.assert_allclose(g[0], fd_e, rtol=1e-5)
    np.testing.assert_allclose(g[1], fd_l, rtol=1e-5)
    assert StateLayout.of(case.sizes).n == 14


@pytest.mark.slow
def test_typical_section_is_one_element_of_the_same_assembly():
    """The typical section (unit span, one element, unit shapes) through the blade's
    assembly equals the descriptor form written out by hand for a 2-DOF section with
    one ONERA element: (Ms - Ja) qdd = Jx x - Cs qd - Ks q, Gammadot from Peters'
    equation with alpha = alpha_p - hdot/u0 (docs/model.md section 6)."""
    sec = typical_section(a=-0.2, x_theta=0.1, mu_mass=20.0, r2=0.24, sigma=0.4)
    on, u0 = Onera(), 1.7
    A = np.asarray(jax.jit(lambda sec: assemble_onera(sec, on, u0).AB(u0, 0.0)[0])(sec))  # one program

    def loads(v):  # x = [h, alpha, hd, alphad, Gamma], then [hdd, alphadd]
        _, al, hd, ald, gam, hdd, _ = v
        alpha, alpha_dot = al - hd / u0, ald - hdd / u0
        L, M = onera_loads(on, sec.b, sec.a, sec.rho, u0, u0, 0.0, alpha, alpha_dot, gam)
        return jnp.stack([L, M, onera_circulation_rate(on, sec.b, u0, u0, alpha, ald, gam)])

    J = np.asarray(jax.jit(jax.jacfwd(loads))(jnp.zeros(7)))
    Ms, Ks = np.asarray(sec.M), np.asarray(sec.K)
    Mhat = np.eye(5)
    Mhat[2:4, 2:4] = Ms - J[:2, 5:]
    Khat = np.zeros((5, 5))
    Khat[:2, 2:4] = np.eye(2)
    Khat[2:4] = J[:2, :5]
    Khat[2:4, :2] -= Ks
    Khat[4] = J[2, :5]
    ref = np.linalg.solve(Mhat, Khat)
    # the assembly's state order [hd, h, alphad, alpha, Gamma]
    perm = [2, 0, 3, 1, 4]
    np.testing.assert_allclose(A, ref[np.ix_(perm, perm)], rtol=1e-12, atol=1e-12 * np.abs(ref).max())

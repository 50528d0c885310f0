"""systems.linsolve.batched_solve, the stage tables' many small solves, against LAPACK
(NumPy's solve): rows that need pivoting, complex systems, broadcasting, the gradient,
and the LAPACK route above SMALL_N."""

import jax
import jax.numpy as jnp
import numpy as np

from jaxblade.systems.linsolve import SMALL_N, batched_solve
import pytest


def _systems(rng, shape, n, r):
    M = rng.standard_normal(shape + (n, n))
    return M, rng.standard_normal(shape + (n, r))


def test_solves_what_lapack_solves_to_its_backward_error():
    rng = np.random.default_rng(3)
    M, R = _systems(rng, (500,), 5, 12)
    M[0] = np.eye(5)[[1, 0, 3, 2, 4]]  # a zero on every diagonal entry: no solve without pivoting
    M[1, 0, 0] = 1e-14  # a tiny leading pivot: the largest in the column is taken instead
    X = np.asarray(jax.jit(batched_solve)(jnp.asarray(M), jnp.asarray(R)))
    resid = np.max(np.abs(np.einsum("bij,bjk->bik", M, X) - R), axis=(1, 2))
    scale = np.linalg.norm(M, axis=(1, 2)) * np.max(np.abs(X), axis=(1, 2))
    assert np.max(resid / scale) < 1e-14  # backward stable, as partial pivoting is
    ref = np.linalg.solve(M, R)
    cond = np.linalg.cond(M)
    assert np.all(np.max(np.abs(X - ref), axis=(1, 2)) / np.max(np.abs(ref), axis=(1, 2)) < 1e-15 * cond * 50)
    np.testing.assert_allclose(X[0], R[0][[1, 0, 3, 2, 4]], rtol=0, atol=1e-15)


@pytest.mark.slow
def test_complex_broadcast_and_gradient():
    rng = np.random.default_rng(4)
    M, R = _systems(rng, (3, 4), 4, 2)
    Mc = M + 1j * rng.standard_normal(M.shape)
    X = np.asarray(batched_solve(jnp.asarray(Mc), jnp.asarray(R[0])))  # R broadcast over the leading 3
    np.testing.assert_allclose(X, np.linalg.solve(Mc, np.broadcast_to(R[0], M.shape[:2] + R.shape[-2:]) + 0j),
                               rtol=1e-12, atol=1e-13)

    def loss(solve, M):
        return jnp.sum(jnp.sin(solve(M, jnp.asarray(R))))

    g = jax.grad(lambda M: loss(batched_solve, M))(jnp.asarray(M))
    g_ref = jax.grad(lambda M: loss(jnp.linalg.solve, M))(jnp.asarray(M))
    np.testing.assert_allclose(np.asarray(g), np.asarray(g_ref), rtol=1e-10, atol=1e-12)


def test_larger_systems_take_lapack():
    rng = np.random.default_rng(5)
    M, R = _systems(rng, (2,), SMALL_N + 1, 3)
    np.testing.assert_allclose(np.asarray(batched_solve(jnp.asarray(M), jnp.asarray(R))), np.linalg.solve(M, R),
                               rtol=1e-10, atol=1e-12)

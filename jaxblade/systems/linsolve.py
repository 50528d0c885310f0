"""Many small linear systems at once (the stage tables' M^-1 [K, C, f] at every stage
time and gust bin): Gauss-Jordan elimination with partial pivoting as array
operations over the batch, unrolled over the n columns. XLA's CPU route for
``jnp.linalg.solve`` calls LAPACK once per matrix, and at n ~ 5 that call, not the
arithmetic, is the cost (the paper case's 16 040 systems of 5 x 5 with 12 right-hand
sides, timed alone on 2 cores: 13.6 ms by LAPACK, 5.3 ms here). Above SMALL_N the
LAPACK route is taken."""

from __future__ import annotations

import jax.numpy as jnp

__all__ = ["batched_solve", "SMALL_N"]

#: the largest n solved by the unrolled elimination (its work is n^2 (n + r), LU's 2/3 n^3)
SMALL_N = 12


def batched_solve(M, R):
    """X with M X = R: M (..., n, n), R (..., n, r), real or complex (the same
    broadcasting of the leading axes as ``jnp.linalg.solve`` with a matrix R). Partial
    pivoting (the row of the largest modulus in the column), as LAPACK's getrf; pure
    and differentiable in both modes."""
    n = M.shape[-1]
    if n > SMALL_N:
        return jnp.linalg.solve(M, R)
    dtype = jnp.result_type(M, R)
    lead = jnp.broadcast_shapes(M.shape[:-2], R.shape[:-2])
    Ab = jnp.concatenate([jnp.broadcast_to(M, lead + M.shape[-2:]).astype(dtype),
                          jnp.broadcast_to(R, lead + R.shape[-2:]).astype(dtype)], axis=-1)
    rows = jnp.arange(n)
    for k in range(n):
        p = k + jnp.argmax(jnp.abs(Ab[..., k:, k]), axis=-1)  # the pivot's row
        pivot_row = jnp.take_along_axis(Ab, p[..., None, None], axis=-2)
        Ab = jnp.where((rows == p[..., None])[..., None], Ab[..., k:k + 1, :], Ab)  # row k to the pivot's place
        pivot_row = pivot_row / pivot_row[..., :, k:k + 1]
        Ab = Ab.at[..., k:k + 1, :].set(pivot_row)
        Ab = Ab - jnp.where((rows == k)[:, None], 0.0, Ab[..., :, k:k + 1]) * pivot_row  # clear column k elsewhere
    return Ab[..., n:]

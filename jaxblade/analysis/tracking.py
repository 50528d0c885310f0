"""Mode tracking by eigenvector continuity (host side, NumPy).

Along a sweep (speeds, rotation speeds) the eigenvalues of neighbouring steps are
paired by the modal assurance criterion (MAC) of their eigenvectors, not by sorting
or by the nearest eigenvalue: an optimal one-to-one assignment (Hungarian,
``scipy.optimize.linear_sum_assignment``) on 1 - MAC, so that every root is kept
(no two branches take the same eigenvalue) and uncoupled modes cross instead of
swapping names where their frequencies pass.
"""

from __future__ import annotations

import numpy as np

__all__ = ["mac", "assign"]


def mac(a, b, weight=None) -> np.ndarray:
    """MAC (-, in [0, 1]) between the columns of a (n, p) and b (n, r), complex or real:
    |a_i^H W b_j|^2 / ((a_i^H W a_i)(b_j^H W b_j)), W = ``weight`` (n, n; identity if
    None, e.g. the mass matrix for structural modes). Shape (p, r)."""
    a, b = np.asarray(a), np.asarray(b)
    Wb = b if weight is None else np.asarray(weight) @ b
    Wa = a if weight is None else np.asarray(weight) @ a
    num = np.abs(a.conj().T @ Wb) ** 2
    na = np.real(np.einsum("ip,ip->p", a.conj(), Wa))
    nb = np.real(np.einsum("ir,ir->r", b.conj(), Wb))
    den = np.outer(na, nb)
    return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)


def assign(prev, cand, weight=None, extra_cost=None) -> np.ndarray:
    """For each column of ``prev`` (n, p) the index of the column of ``cand`` (n, r),
    r >= p, that continues it: the one-to-one assignment minimising the sum of
    1 - MAC (plus ``extra_cost`` (p, r), if given). Returns (p,) int, all distinct."""
    import scipy.optimize  # here, not at import (issue 17: `import jaxblade` stays light)

    cost = 1.0 - mac(prev, cand, weight)
    if extra_cost is not None:
        cost = cost + np.asarray(extra_cost)
    rows, cols = scipy.optimize.linear_sum_assignment(cost)
    out = np.empty(np.asarray(prev).shape[1], int)
    out[rows] = cols
    return out

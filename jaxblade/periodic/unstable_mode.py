"""The mode an unstable periodic system grows in (issue 29), host side.

An unstable verdict (a Floquet multiplier |rho| >= 1) names its cause by the mode: the
eigenvector of each multiplier on or outside the unit circle, its displacement part
q = [W, Phi] projected on the structure's own M-normalised modes (eta = Phi^T M q),
is named by the structural mode holding most of its energy |eta_m|^2, with the names
of flutter's branches ('flap 2', 'torsion 1': :func:`jaxblade.analysis.flutter.structural_labels`).
Its growth rate is ln|rho| / T (1/s). For the steady (mu = 0) blade the monodromy is
e^(A T), so its eigenvectors are those of A and the growth rate is Re p of the
eigenvalue `jaxblade flutter` follows at that speed.
"""

from __future__ import annotations

import math

import numpy as np

from ..analysis.flutter import energy_shares, structural_labels, structural_modes
from ..errors import UnstableSystemError

__all__ = ["ONERA_CAUSE", "unstable_modes", "rounding_modulus", "onera_q_index", "unstable_mode_clause",
           "with_unstable_modes"]

#: What changes an unstable verdict of the ONERA system, in its message: zero structural
#: damping, the apparent-mass placement.
ONERA_CAUSE = ("with zero structural damping the ONERA branches can be undamped at low speed: structural damping "
               "([blade] damping_ratio, e.g. 0.02; 0.04 for the rotor strip, docs/rotor.md) or the apparent mass "
               "at midchord (--apparent-mass-at midchord) changes it; `jaxblade flutter` follows the mode's branch "
               "over speed")

#: |rho| from which a multiplier counts as unstable (as ``floquet.check_stable``).
UNSTABLE_MODULUS = 1.0 - 1e-12


def unstable_modes(mono, T, M, K, n_flap: int, q_index) -> list[dict]:
    """The unstable Floquet modes of a periodic system, largest |rho| first, one per
    complex-conjugate pair: dicts of mode (the structural mode's name), share (its
    fraction of the eigenvector's modal energy), growth_rate_per_s (ln|rho| / T; inf
    where rho is not finite) and multiplier (complex). Only the multipliers the
    eigenvalues resolve: |rho| above their rounding, n eps ||mono||_2 of the balanced
    monodromy (``rounding_modulus``).
    Beside a largest |rho| of 1e16 that is |rho| of order 10: a smaller multiplier there
    is not told apart from zero, and neither its growth nor its mode is a fact.

    mono (n, n): the monodromy (or the step maps' product) over the period T (s); M, K
    (N, N): the structural mass and stiffness over [W, Phi] (kg m^2, N m), the first
    n_flap of them flap coordinates; q_index (N,): where [W, Phi] lie in the state (the
    ONERA state's w and phi slices, :func:`onera_q_index`; the classical [q, qd]'s first N)."""
    mono = np.asarray(mono)
    if not np.all(np.isfinite(mono)):
        return []
    rho, vec = np.linalg.eig(mono)
    floor = rounding_modulus(mono)
    _, phi_modes = structural_modes(M, K)
    Ms = np.asarray(M)
    labels = structural_labels(Ms, phi_modes, n_flap)
    q_index = np.asarray(q_index)
    out = []
    for k in np.argsort(-np.abs(rho)):
        r = complex(rho[k])
        if not abs(r) >= UNSTABLE_MODULUS or abs(r) <= floor:
            break
        if r.imag < -1e-12 * abs(r):
            continue  # the conjugate of one listed
        v = vec[:, k]
        shares = energy_shares(Ms, phi_modes, labels, v[q_index])
        mode = max(shares, key=shares.get)
        out.append(dict(mode=mode, share=shares[mode], growth_rate_per_s=math.log(abs(r)) / float(T),
                        multiplier=r))
    return out


def rounding_modulus(mono) -> float:
    """n eps ||B||_2, B the monodromy (n, n) balanced as LAPACK's eigensolver balances it
    before its QR iterations (``scipy.linalg.matrix_balance``): the backward error of the
    eigenvalues, under which a multiplier is at the level of their rounding."""
    import scipy.linalg  # here, not at import (issue 17: `import jaxblade` stays light)

    mono = np.asarray(mono)
    return float(mono.shape[0] * np.finfo(float).eps * np.linalg.norm(scipy.linalg.matrix_balance(mono)[0], 2))


def onera_q_index(layout) -> np.ndarray:
    """The [W, Phi] entries of the ONERA state (``systems.onera.StateLayout``)."""
    return np.r_[layout.w, layout.phi]


def unstable_mode_clause(modes: list[dict], listed: int = 4) -> str:
    """The message's clause naming the unstable modes (:func:`unstable_modes`), the
    fastest growing first, at most ``listed`` of them; '' when there are none."""
    if not modes:
        return ""
    m0 = modes[0]
    s = (f"; the growing Floquet mode is {m0['mode']} ({100 * m0['share']:.3g} % of its eigenvector's modal energy; "
         f"growth rate ln|rho|/T = {m0['growth_rate_per_s']:.4g} 1/s)")
    if len(modes) > 1:
        more = ", ".join(f"{m['mode']} ({m['growth_rate_per_s']:.4g} 1/s)" for m in modes[1:listed])
        s += f"; {len(modes) - 1} more unstable: {more}" + (", ..." if len(modes) > listed else "")
    return s


def with_unstable_modes(exc: UnstableSystemError, modes: list[dict]) -> UnstableSystemError:
    """``exc`` again with the clause naming its modes inserted after its verdict (before
    its cause), and the modes in its ``modes`` attribute."""
    msg = str(exc)
    cut = msg.find("; no stationary variance exists")
    clause = unstable_mode_clause(modes)
    if cut >= 0:
        end = cut + len("; no stationary variance exists")
        msg = msg[:end] + clause + msg[end:]
    else:
        msg += clause
    return UnstableSystemError(msg, multiplier=exc.multiplier, growth_rate=exc.growth_rate, modes=modes,
                               n_steps=exc.n_steps)

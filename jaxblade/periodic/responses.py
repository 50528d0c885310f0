"""The paper's Eqs. 27-29: cyclostationary variances from the complex tip responses
y = H_c + i H_s of each gust bin, and the azimuth grid and bin weights every
frequency-domain method shares."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from ..errors import InputError


def azimuth_grid(n_azimuth: int):
    """Azimuth bin centres psi_k = (k + 1/2) 2 pi / n (rad), k = 0..n-1 (NumPy)."""
    return (np.arange(n_azimuth) + 0.5) * 2.0 * np.pi / n_azimuth


def variance_from_responses(y, weights):
    """Eqs. 27-29 from the complex tip responses.

    y: (n_bins, n_t, 4) complex, y = H_c + i H_s for the rows (w_tip, phi_tip,
    w_tip_dot, phi_tip_dot) (units per rad of alpha_G); weights: (n_bins,) G(f_i) df
    (rad^2). Returns dict of (n_t,) arrays: var_w (m^2), var_phi (rad^2), var_wdot
    (m^2/s^2), var_phidot (rad^2/s^2), cov_w_wdot (m^2/s), cov_phi_phidot (rad^2/s).
    """
    p2 = jnp.einsum("i,itk->tk", weights, jnp.abs(y) ** 2)
    cw = jnp.einsum("i,it->t", weights, jnp.real(y[..., 0] * jnp.conj(y[..., 2])))
    cp = jnp.einsum("i,it->t", weights, jnp.real(y[..., 1] * jnp.conj(y[..., 3])))
    return dict(var_w=p2[:, 0], var_phi=p2[:, 1], var_wdot=p2[:, 2], var_phidot=p2[:, 3],
                cov_w_wdot=cw, cov_phi_phidot=cp)


def bin_weights(case):
    g = case.gust
    return g.alpha_psd * g.bin_width_hz * jnp.ones(g.n_bins)


def check_grid(n_azimuth, steps_per_azimuth):
    for name, v, lo in (("n_azimuth", n_azimuth, 4), ("steps_per_azimuth", steps_per_azimuth, 1)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= 100_000:
            raise InputError(name, v, f"an integer in [{lo}, 100000]")


#: Steps a period (rounded up to a multiple of the azimuth count): RK4 needs
#: h |lambda| < 2.8 for the stiffest mode (~1300 rad/s in the bin-shifted frame).
DEFAULT_STEPS_PER_PERIOD = 200


def resolve_steps_per_azimuth(n_azimuth, steps_per_azimuth):
    if steps_per_azimuth is None:
        return -(-DEFAULT_STEPS_PER_PERIOD // max(int(n_azimuth), 1))
    return steps_per_azimuth

"""The oncoming flow and the gust inputs as functions of time (docs/model.md section 4).

U(t) = u0 (1 + mu sin(Omega t)) + u_eta(t), in m/s; azimuth psi = Omega t mod 2 pi.
"""

from __future__ import annotations

import jax.numpy as jnp

from ..params import Flow


def pulsating_stream(flow: Flow, t):
    """U(t) (m/s) and dU/dt (m/s^2) of the deterministic pulsating stream, t in s."""
    wt = flow.omega * t
    U = flow.u0 * (1.0 + flow.mu * jnp.sin(wt))
    Udot = flow.u0 * flow.mu * flow.omega * jnp.cos(wt)
    return U, Udot


def period(flow: Flow):
    """T = 2 pi / Omega (s)."""
    return 2.0 * jnp.pi / flow.omega


def azimuth(flow: Flow, t):
    """psi = Omega t mod 2 pi (rad); psi = 0 is mean flow, rising."""
    return jnp.mod(flow.omega * t, 2.0 * jnp.pi)

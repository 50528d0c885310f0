"""The paper's deterministic alternative excitation: a linear frequency sweep.

    x(t) = A cos(theta(tau) + phi0),  theta(tau) = 2 pi (f0 tau + (f1 - f0) tau^2 / (2 T)),
    tau = (t - t0) mod T,

sweeps the instantaneous frequency f0 + (f1 - f0) tau / T linearly over the band
once every T seconds (repeated as a sawtooth). It spends equal time at every
frequency of the band, so its PSD approximates a flat band (the paper's Fig. 7 solid
line). The amplitude is chosen so that its mean square A^2/2 equals the band
variance level (f1 - f0): A = sqrt(2 level (f1 - f0)) (:func:`sweep_amplitude`);
the exact mean square over one sweep differs from A^2/2 by the Fresnel term
(A^2/2) mean(cos 2 theta), of order 1/sqrt((f1 - f0) T).

The paper's u_eta sweep quotes an amplitude of 0.02 u0: that is :func:`chirp` with
amplitude 0.02 u0 (rms 0.02 u0 / sqrt 2), or :func:`linear_sweep` with variance
(0.02 u0)^2 / 2. :func:`linear_sweep` (t, f0, f1, sweep_s, variance) takes the mean
square, :func:`sweep_for_band` the flat level.
"""

from __future__ import annotations

import jax.numpy as jnp

from ..checks import band, number, scalar

__all__ = ["sweep_amplitude", "chirp", "linear_sweep", "sweep_for_band"]


def sweep_amplitude(level, band_hz):
    """A = sqrt(2 level (f1 - f0)) (units) for a flat level (units^2/Hz) on band_hz."""
    f0, f1 = _check_band(band_hz)
    scalar("level", level, lo=0.0, allowed="a PSD level >= 0 (units^2/Hz)")
    return jnp.sqrt(2.0 * jnp.asarray(level) * (f1 - f0))


def _check_band(band_hz):
    return band(float(band_hz[0]), float(band_hz[1]), name="band_hz")


def chirp(t, amplitude, f0_hz, f1_hz, sweep_s, phase=0.0, t0_s=0.0):
    """A cos(theta(tau) + phase): a linear sweep f0 -> f1 (Hz) repeated every sweep_s (s).

    t: times (s), any shape; amplitude A (units, may be traced); phase (rad);
    t0_s: start of the first sweep (s). Returns t's shape, in the amplitude's units.
    """
    f0, f1 = _check_band((f0_hz, f1_hz))
    number("sweep_s", sweep_s, lo=0.0, lo_open=True, allowed="a sweep duration > 0 (s)")
    tau = jnp.mod(jnp.asarray(t) - t0_s, sweep_s)
    theta = 2.0 * jnp.pi * (f0 * tau + (f1 - f0) * tau**2 / (2.0 * sweep_s))
    return amplitude * jnp.cos(theta + phase)


def linear_sweep(t, f0_hz, f1_hz, sweep_s, variance, phase=0.0, t0_s=0.0):
    """The sweep f0 -> f1 (Hz), period sweep_s (s), whose mean square A^2/2 is
    ``variance`` (units^2; for a flat band, level (f1 - f0)): A = sqrt(2 variance).

    t (s) any shape; returns t's shape in units. ``variance`` may be traced.
    """
    scalar("variance", variance, lo=0.0, allowed="a mean square >= 0 (units^2)")
    return chirp(t, jnp.sqrt(2.0 * jnp.asarray(variance)), f0_hz, f1_hz, sweep_s, phase, t0_s)


def sweep_for_band(t, level, band_hz, sweep_s, phase=0.0):
    """The sweep over band_hz whose mean square A^2/2 equals level (f1 - f0) (units^2),
    for a flat level in units^2/Hz."""
    f0, f1 = _check_band(band_hz)
    return chirp(t, sweep_amplitude(level, band_hz), f0, f1, sweep_s, phase)

"""The stability boundary of a rotor in forward flight: the rotation speed at which the
periodic ONERA forward-flight system (docs/model.md "Forward flight") first has a
Floquet multiplier outside the unit circle -- the rotor's flutter (or divergence)
speed, the counterpart of :mod:`jaxblade.analysis.flutter` for a blade whose stream
is its own rotation.

At each rotation speed Omega_R of a grid (the case's advance ratio, inflow, pitch and
hub held; the rotating structure's stiffening at that speed), the growth rate of the
least stable Floquet mode

    sigma(Omega_R) = ln(max |rho|) / T,   T = 2 pi / Omega_R     (1/s)

comes from one period's monodromy (``periodic.exact.onera_multipliers``; hover,
mu_R = 0, is time-invariant and sigma is the largest real part of the eigenvalues).
Every sign change of sigma on the grid is refined by bisection; the instability speed
is the first where sigma turns positive.
The step count of a period keeps h |lambda| <= H_LAMBDA for the blade's fastest mode
at the grid's top speed's stiffness (``periodic.stepcount``), and every verdict near
the boundary is checked at half the step: the boundary it gives is reported beside
the first, so a coarse integration cannot pass for an instability.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..compiled import jitted
from ..systems.build import check_rotor, onera_parts, require_rotor, rotor_case
from ..checks import integer, number
from ..errors import InputError
from ..integrate.timegrid import highest_frequency_hz
from ..limits import blame, check_resources, rotor_stability_estimate
from ..periodic.exact import onera_multipliers
from ..periodic.floquet import growth_rate
from ..periodic.responses import DEFAULT_STEPS_PER_PERIOD
from ..periodic.stepcount import H_LAMBDA

__all__ = ["RotorStability", "rotor_stability", "check_sweep_resources", "MAX_GRID"]

#: the most rotation speeds of one sweep
MAX_GRID = 2000


@dataclasses.dataclass(frozen=True)
class RotorStability:
    """The sweep: speeds_rad_s (n,), growth_rate_per_s (n,) (sigma, 1/s; < 0 stable),
    max_modulus (n,) (max |rho|, -); instability_speed_rad_s: the lowest Omega_R of the
    range where sigma crosses zero from below (None: none), with its check at half the
    step (instability_speed_check_rad_s; None: not confirmed there); multiplier: the
    least stable multiplier just above that boundary (complex, or None); boundaries:
    every sign change of sigma on the grid, refined; note: what the sweep found."""

    speeds_rad_s: np.ndarray
    growth_rate_per_s: np.ndarray
    max_modulus: np.ndarray
    instability_speed_rad_s: float | None
    instability_speed_check_rad_s: float | None
    multiplier: complex | None
    steps_per_period: int  # at the lowest speed (fewer, with the same step bound, above)
    advance_ratio: float
    note: str
    boundaries: tuple = ()  # every sign change: dict(speed_rad_s, check_rad_s, kind, unstable_side)

    def to_json(self) -> dict:
        m = self.multiplier
        fin = lambda a: [float(x) if math.isfinite(x) else None for x in a]  # noqa: E731 (overflow: None)
        return dict(speeds_rad_s=self.speeds_rad_s.tolist(), growth_rate_per_s=fin(self.growth_rate_per_s),
                    max_modulus=fin(self.max_modulus), instability_speed_rad_s=self.instability_speed_rad_s,
                    instability_speed_check_rad_s=self.instability_speed_check_rad_s,
                    multiplier_modulus=None if m is None else abs(m),
                    multiplier_angle_rad=None if m is None else math.atan2(m.imag, m.real),
                    steps_per_period=self.steps_per_period, advance_ratio=self.advance_ratio, note=self.note,
                    boundaries=[{k: v for k, v in b.items() if k != "unstable_side"} for b in self.boundaries])


def _at_speed(case, speed):
    return dataclasses.replace(case, rotor=dataclasses.replace(case.rotor, speed=float(speed)))


def _step_bound(case, speed_max) -> float:
    """The largest step (s) with h |lambda| <= H_LAMBDA for the fastest mode at the top
    speed (the stiffest blade of the sweep)."""
    f_model, _ = highest_frequency_hz(rotor_case(_at_speed(case, speed_max)))
    return H_LAMBDA / (2 * math.pi * f_model)


def _steps(speed, h_max) -> int:
    """Steps of one revolution at ``speed`` with a step <= h_max: DEFAULT_STEPS_PER_PERIOD
    times a power of two (few distinct counts: few compiles)."""
    need = 2 * math.pi / float(speed) / h_max
    return DEFAULT_STEPS_PER_PERIOD * 2 ** max(0, math.ceil(math.log2(need / DEFAULT_STEPS_PER_PERIOD)))


def _rate(case, speed, h_max):
    """(sigma 1/s, max |rho|, the least stable multiplier) at Omega_R = speed."""
    n = _steps(speed, h_max)
    at = _at_speed(case, speed)
    mult = np.asarray(jitted(onera_multipliers, n_steps=n)(at, onera_parts(at)))
    T = 2 * math.pi / float(speed)
    if not np.all(np.isfinite(mult)):  # the monodromy overflowed: unbounded growth
        return math.inf, math.inf, complex(math.inf)
    rho = float(np.max(np.abs(mult)))
    return growth_rate(rho, T), rho, complex(mult[0])


def _bisect(f, lo, hi, xtol):
    for _ in range(200):
        if hi - lo <= xtol * max(1.0, hi):
            break
        mid = 0.5 * (lo + hi)
        if f(mid) < 0:
            lo = mid
        else:
            hi = mid
    return lo, hi


def check_sweep_resources(case, speed_min: float, speed_max: float, n_grid: int) -> float:
    """InputError naming n_grid or speed_min (the lowest speed takes the most steps a
    revolution) where the sweep's predicted work or memory
    (:func:`jaxblade.limits.rotor_stability_estimate`) is beyond the limits; else the
    sweep's largest RK4 step (s). Host side, before the sweep compiles its monodromies."""
    h = _step_bound(case, speed_max)
    n0 = _steps(speed_min, h)
    check_resources(*blame({"n_grid": (n_grid, n_grid / 40.0), "speed_min": (speed_min, n0 / DEFAULT_STEPS_PER_PERIOD)}),
                    **rotor_stability_estimate(n_grid, n0, case.sizes.n_state))
    return h


def rotor_stability(case, speed_min: float, speed_max: float, *, n_grid: int = 40,
                    xtol: float = 1e-6, progress=None) -> RotorStability:
    """The stability sweep of a rotor case over Omega_R in [speed_min, speed_max]
    (rad/s, 0 < min < max) on ``n_grid`` speeds, the boundary refined to a relative
    ``xtol`` (module docstring). The case's own Rotor.speed is not used; its limits
    (``systems.build.check_rotor``) are checked at both ends first. progress: None or
    progress(done, total), called after each grid speed (total: the grid), then after
    each boundary refined (the total grows by one per boundary found)."""
    require_rotor(case, "the rotor stability sweep", "flutter")
    lo = number("speed_min", speed_min, lo=0.0, lo_open=True, allowed="a rotation speed > 0 (rad/s)")
    hi = number("speed_max", speed_max, lo=0.0, lo_open=True, allowed="a rotation speed > 0 (rad/s)")
    if not hi > lo:
        raise InputError("speed_max", hi, f"a rotation speed above speed_min = {lo} rad/s")
    n_grid = integer("n_grid", n_grid, lo=2, hi=MAX_GRID)
    number("xtol", xtol, lo=0.0, lo_open=True, hi=0.1)
    for w in (lo, hi):
        check_rotor(_at_speed(case, w), rotational=True)  # (the turbulence does not enter stability)
    h = check_sweep_resources(case, lo, hi, n_grid)
    n0 = _steps(lo, h)
    speeds = np.linspace(lo, hi, n_grid)
    say = progress or (lambda done, total: None)
    out = []
    for w in speeds:
        out.append(_rate(case, w, h))
        say(len(out), n_grid)
    sig = np.array([o[0] for o in out])
    rho = np.array([o[1] for o in out])
    adv = float(case.rotor.advance_ratio)
    fine = lambda w: _rate(case, w, 0.5 * h)[0]  # noqa: E731
    bounds = []
    changes = np.nonzero(np.sign(sig[:-1]) != np.sign(sig[1:]))[0]
    for i in changes:
        x0, x1 = float(speeds[i]), float(speeds[i + 1])
        up = bool(sig[i] < 0)
        g = (lambda w: _rate(case, w, h)[0]) if up else (lambda w: -_rate(case, w, h)[0])
        a, b = _bisect(g, x0, x1, xtol)
        # the verdict again at half the step: the boundary must be there too
        f0, f1 = fine(x0), fine(x1)
        check = None
        if (f0 < 0 <= f1) if up else (f1 < 0 <= f0):
            a2, b2 = _bisect(fine if up else (lambda w: -fine(w)), x0, x1, xtol)
            check = 0.5 * (a2 + b2)
        bounds.append(dict(speed_rad_s=0.5 * (a + b), check_rad_s=check,
                           kind="destabilizing" if up else "stabilizing", unstable_side=b if up else a))
        say(n_grid + len(bounds), n_grid + len(changes))
    first = next((bd for bd in bounds if bd["kind"] == "destabilizing"), None)
    parts = []
    if sig[0] >= 0:
        parts.append(f"unstable at speed_min = {lo:g} rad/s (growth rate {sig[0]:.4g} 1/s)")
    for bd in bounds:
        parts.append(f"{'unstable' if bd['kind'] == 'destabilizing' else 'stable'} above {bd['speed_rad_s']:.6g} "
                     f"rad/s ({bd['speed_rad_s'] * 30 / math.pi:.6g} rpm)"
                     + ("" if bd["check_rad_s"] is not None else " (NOT confirmed at half the step: refine)"))
    if not bounds and sig[0] < 0:
        parts.append(f"stable over [{lo:g}, {hi:g}] rad/s (largest growth rate {np.max(sig):.4g} 1/s at "
                     f"{speeds[int(np.argmax(sig))]:g} rad/s)")
    note = f"mu_R = {adv:g}: " + "; ".join(parts)
    if first is None:
        return RotorStability(speeds, sig, rho, None, None, None, n0, adv, note, tuple(bounds))
    mult = _rate(case, first["unstable_side"], h)[2]
    w_c, w_check = first["speed_rad_s"], first["check_rad_s"]
    note += (f". At the first boundary |rho| = {abs(mult):.6g}, arg rho = "
             f"{math.degrees(math.atan2(mult.imag, mult.real)):.4g} deg")
    return RotorStability(speeds, sig, rho, w_c, w_check, mult, n0, adv, note, tuple(bounds))

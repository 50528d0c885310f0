"""Gradient-based identification of the ONERA coefficients (issue 7).

The ONERA element (:mod:`jaxblade.aero.onera`) has a lag lambda_l that the paper
could not measure for the pulsating stream (it assumes 0.15 and 0.3). Here lambda_l
(and, where they enter, a0_l, s_l, delta_l) are fitted to a target by minimizing a
mean-square loss with gradients through the model:

- ``"lift"``: the classical L/L0 over one settled cycle of the pulsating stream
  (MODEL.md section 7) on a grid of (k_Omega, mu); the ONERA cycles come from the
  ``lax.scan`` of the circulation equation (periodic start,
  :func:`jaxblade.aero.lift.onera_lift_cycle`), vmapped over the grid and
  differentiated in reverse mode through the scan. Normalization: ``"own"`` divides
  each model's lift by its own steady lift at u0 (classical 2 pi rho b theta0 u0^2,
  ONERA rho b a0 theta0 u0^2), so that the comparison is of the unsteady response and
  not of the lift-curve slopes 2 pi vs 5.9; ``"paper"`` divides both by the paper's
  L0 = rho b 5.9 theta0 u0^2 (needed when a0 is fitted: then the level identifies it).
- ``"wagner"``: Wagner's exact indicial function against ONERA's pitch step
  1 - (1 - delta/a0) e^(-lam tau) (integrated with ``lax.scan``), tau in [0, tau_max].
- ``"kussner"``: Kussner's exact function against ONERA's plunge step 1 - e^(-lam tau).
- ``"theodorsen"``: C(k) against ONERA's lag C1(k) = lam/(lam + ik) over a band of k
  (mean |C1 - C|^2).

Bounds by reparametrization, not clipping: each fitted value is lo + (hi - lo)
sigmoid(z) with z unconstrained (:data:`BOUNDS`).

Optimizer: optax's L-BFGS with its zoom line search. The problems are small (1-3
parameters), smooth and deterministic, so a quasi-Newton method converges in tens
of iterations where Adam would need thousands and a learning-rate schedule; the line
search makes it robust from a start far from the optimum. Convergence: the gradient
norm in z falls below ``gtol``, or the loss changes by less than ``ftol`` (relative)
on two consecutive iterations; else it stops at ``max_iter`` with
``converged=False`` and its loss (never an error). A non-finite loss raises: it
would mean a broken model, which optax would otherwise skip silently.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np

from ..aero import lift as LF
from ..aero.functions import kussner_exact, lag_function, theodorsen, wagner_exact
from ..errors import InputError
from ..params import Onera
from ..units import RHO_AIR

__all__ = ["BOUNDS", "TARGETS", "ALLOWED", "Problem", "FitResult", "make_problem", "fit_onera",
           "to_unconstrained", "to_physical", "loss_function", "PAPER_LAMBDAS"]

#: (lo, hi) of each fittable coefficient; the fit moves inside these open intervals.
BOUNDS = {"lam": (0.01, 2.0), "a0": (2.0, 8.0), "s": (0.0, 10.0), "delta": (0.0, 8.0)}
#: CLI names -> Onera field names.
CLI_NAMES = {"lambda": "lam", "a0": "a0", "s": "s", "delta": "delta"}
TARGETS = ("lift", "wagner", "kussner", "theodorsen")
#: the coefficients that enter each target's model (the others cannot be identified by it).
ALLOWED = {"lift": ("lam", "a0", "s"), "wagner": ("lam", "delta"), "kussner": ("lam",),
           "theodorsen": ("lam",)}
PAPER_LAMBDAS = (0.15, 0.3)
A0_PAPER = 5.9


def to_unconstrained(value, bounds):
    """z = logit((value - lo)/(hi - lo)) for lo < value < hi."""
    lo, hi = bounds
    u = (value - lo) / (hi - lo)
    return jnp.log(u) - jnp.log1p(-u)


def to_physical(z, bounds):
    """lo + (hi - lo) sigmoid(z): always inside (lo, hi), smooth in z."""
    lo, hi = bounds
    return lo + (hi - lo) * jax.nn.sigmoid(z)


@dataclass(frozen=True)
class Problem:
    """A fitting target: ``model(onera)`` (jnp, differentiable) against ``target``.

    x: the target's axis (NumPy; k_Omega per curve for "lift", tau, or k);
    target: the target values (same shape as the model's output; complex for
    "theodorsen"); curves: (labels, x values) of each plotted curve.
    """

    name: str
    x: np.ndarray
    target: np.ndarray
    model: Callable
    x_label: str
    info: dict = field(default_factory=dict)

    def loss(self, onera):
        r = self.model(onera) - jnp.asarray(self.target)
        return jnp.mean(jnp.real(r * jnp.conj(r)))


def _lift_problem(u0, mu, k_omega, normalize, n_steps):
    b, theta0 = LF.B_TABLE1, math.radians(3.0)
    k_grid, mu_grid = np.meshgrid(np.asarray(k_omega, float), np.asarray(mu, float), indexing="ij")
    kk, mm = k_grid.ravel(), mu_grid.ravel()
    if np.any(kk <= 0) or not np.all(np.isfinite(kk)):
        raise InputError("k_omega", kk.tolist(), "reduced frequencies > 0")
    if np.any(mm < 0) or np.any(mm >= 1):
        raise InputError("mu", mm.tolist(), "pulsation amplitudes in [0, 1)")
    # static RK4 steps that resolve the fastest admissible lag at the lowest k
    n = LF.required_steps(BOUNDS["lam"][1], kk, minimum=n_steps)
    ref = Onera()
    target = []
    for k, m in zip(kk, mm):
        _, r = LF.classical_lift_cycle(ref, b, RHO_AIR, u0, m, LF.omega_from_k(k, b, u0), theta0, n)
        target.append(np.asarray(r) * (ref.a0 / (2 * math.pi) if normalize == "own" else 1.0))
    target = np.stack(target)
    kj, mj = jnp.asarray(kk), jnp.asarray(mm)

    def model(onera):
        def one(k, m):
            d = LF.onera_lift_cycle(onera, b, RHO_AIR, u0, m, LF.omega_from_k(k, b, u0), theta0, n)
            return d["ratio"]

        r = jax.vmap(one)(kj, mj)
        return r if normalize == "own" else r * (onera.a0 / A0_PAPER)

    return Problem("lift", np.stack([kk, mm], axis=1), target, model, "psi/2pi",
                   dict(u0=u0, normalize=normalize, n_steps=n, k_omega=kk.tolist(), mu=mm.tolist()))


def _step_problem(kind, tau_max, n_tau):
    tau = np.linspace(0.0, tau_max, n_tau + 1)
    target = wagner_exact(tau) if kind == "wagner" else kussner_exact(tau)

    def model(onera):
        _, g = LF.onera_step_response(tau_max, onera, "pitch" if kind == "wagner" else "plunge", n_tau)
        return g

    return Problem(kind, tau, np.asarray(target), model, "tau = u0 t / b", dict(tau_max=tau_max))


def _theodorsen_problem(k_band, n_k):
    lo, hi = k_band
    if not (0 < lo < hi):
        raise InputError("k_band", list(k_band), "0 < k_lo < k_hi")
    k = np.geomspace(lo, hi, n_k)
    target = np.asarray(theodorsen(k))
    kj = jnp.asarray(k)
    return Problem("theodorsen", k, target, lambda onera: lag_function(kj, onera.lam), "k",
                   dict(k_band=[lo, hi]))


def make_problem(target="lift", *, u0=20.0, mu=(0.1,), k_omega=None, normalize=None, fit=("lam",),
                 n_steps=128, tau_max=40.0, n_tau=200, k_band=(0.02, 1.5), n_k=40):
    """Build a :class:`Problem`. target in :data:`TARGETS`.

    lift: u0 (m/s), mu (sequence, -), k_omega (sequence, -; default 12 points on
    [0.02, 1.5], the range of Figs. 4-5), normalize ("own"/"paper"; default "paper"
    if a0 is fitted, else "own"), n_steps (minimum RK4 steps per cycle; raised to
    resolve lam = 2 at the lowest k). wagner/kussner: tau_max, n_tau (grid of n_tau + 1
    points from 0). theodorsen: k_band (lo, hi), n_k log-spaced points.
    """
    if target not in TARGETS:
        raise InputError("target", target, f"one of {', '.join(TARGETS)}")
    if target == "lift":
        if k_omega is None:
            k_omega = np.linspace(0.02, 1.5, 12)
        if normalize is None:
            normalize = "paper" if "a0" in fit else "own"
        if normalize not in ("own", "paper"):
            raise InputError("normalize", normalize, "'own' or 'paper'")
        if normalize == "own" and "a0" in fit:
            raise InputError("normalize", normalize, "'paper' when a0 is fitted (with 'own' it cancels)")
        if not (math.isfinite(u0) and u0 > 0):
            raise InputError("u0", u0, "a speed > 0 (m/s)")
        from ..checks import numbers

        numbers("mu", mu, lo=0.0, hi=1.0, hi_open=True, allowed="pulsation amplitudes in [0, 1)")
        return _lift_problem(u0, np.atleast_1d(mu), np.atleast_1d(k_omega), normalize, n_steps)
    if target in ("wagner", "kussner"):
        if not (0 < tau_max <= 100):
            raise InputError("tau_max", tau_max, "semichords in (0, 100]")
        return _step_problem(target, tau_max, n_tau)
    return _theodorsen_problem(k_band, n_k)


@dataclass(frozen=True)
class FitResult:
    """The outcome of :func:`fit_onera` (host values).

    values: fitted coefficients by Onera field name; onera: the fitted Onera; loss,
    loss_start: mean-square misfit at the end and at the start; iterations;
    converged (by the criterion, see the module docstring); grad_norm (in z);
    history: loss per iteration; x, target, fitted, start: curves for plotting.
    """

    target: str
    values: dict
    onera: Onera
    loss: float
    loss_start: float
    iterations: int
    converged: bool
    grad_norm: float
    history: np.ndarray
    x: np.ndarray
    target_curve: np.ndarray
    fitted_curve: np.ndarray
    start_curve: np.ndarray
    info: dict


def _check_fit(problem, names):
    names = tuple(names)
    allowed = ", ".join(f"{n} ({'lambda' if n == 'lam' else n})" for n in ALLOWED[problem.name])
    if not names:
        raise InputError("fit", list(names), "at least one of " + allowed)
    bad = [n for n in names if n not in ALLOWED[problem.name]]
    if bad or len(set(names)) != len(names):
        raise InputError("fit", list(names), f"distinct names among {allowed} for target "
                         f"{problem.name!r} (the others do not enter its model, or only as a ratio)")
    return names


def loss_function(problem, names, start):
    """The loss as a function of the unconstrained vector z (one entry per name)."""

    def loss_z(z):
        vals = {n: to_physical(z[i], BOUNDS[n]) for i, n in enumerate(names)}
        return problem.loss(dataclasses.replace(start, **vals))

    return loss_z


def fit_onera(problem, fit=("lam",), start=None, *, max_iter=200, gtol=1e-10, ftol=1e-12):
    """Fit the named ONERA coefficients to ``problem`` with optax L-BFGS.

    problem: from :func:`make_problem` (or a custom :class:`Problem`); fit: Onera field
    names (see :data:`ALLOWED`); start: the Onera to start from (default the paper's
    NACA 0012 values; each fitted value must lie inside :data:`BOUNDS`).
    Returns a :class:`FitResult`.
    """
    import optax

    names = _check_fit(problem, fit)
    start = start if start is not None else Onera()
    for n in names:
        lo, hi = BOUNDS[n]
        v = float(getattr(start, n))
        if not lo < v < hi:
            raise InputError(f"start.{n}", v, f"a value in the open interval ({lo}, {hi})")
    if not (isinstance(max_iter, int) and max_iter >= 1):
        raise InputError("max_iter", max_iter, "an integer >= 1")
    loss_z = loss_function(problem, names, start)
    z = jnp.array([float(to_unconstrained(float(getattr(start, n)), BOUNDS[n])) for n in names])
    opt = optax.lbfgs()
    value_and_grad = optax.value_and_grad_from_state(loss_z)

    @jax.jit
    def step(z, state):
        value, grad = value_and_grad(z, state=state)
        updates, state = opt.update(grad, state, z, value=value, grad=grad, value_fn=loss_z)
        return optax.apply_updates(z, updates), state, value, jnp.linalg.norm(grad)

    state = opt.init(z)
    history, converged, small, gnorm = [], False, 0, float("inf")
    it = 0
    for it in range(1, max_iter + 1):
        z_new, state, value, gn = step(z, state)
        value, gnorm = float(value), float(gn)
        if not (math.isfinite(value) and math.isfinite(gnorm)):
            raise InputError("start", {n: float(getattr(start, n)) for n in names},
                             "a start where the ONERA loss is finite (it was not: the model is broken here)")
        history.append(value)  # the loss at z (before this update)
        if gnorm < gtol:
            converged = True
            break
        if len(history) > 1 and abs(history[-2] - value) <= ftol * max(abs(value), 1e-300):
            small += 1
            if small >= 2:
                converged = True
                break
        else:
            small = 0
        z = z_new
    final = float(loss_z(z))
    vals = {n: float(to_physical(z[i], BOUNDS[n])) for i, n in enumerate(names)}
    fitted = dataclasses.replace(start, **vals)
    return FitResult(
        target=problem.name, values=vals, onera=fitted, loss=final, loss_start=history[0] if history else final,
        iterations=it, converged=converged, grad_norm=gnorm, history=np.asarray(history),
        x=np.asarray(problem.x), target_curve=np.asarray(problem.target),
        fitted_curve=np.asarray(problem.model(fitted)), start_curve=np.asarray(problem.model(start)),
        info=dict(problem.info),
    )

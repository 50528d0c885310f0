"""Sensitivities of the exact tip variances to every physical parameter.

The exact periodic steady-state variance (:mod:`jaxblade.periodic.exact`) is a smooth function
of every leaf of the Case (blade: R, b, EI, GJ, m, K_m (or I), K_phi, e, a, g, zeta; flow: u0,
mu, omega, theta0, rho; onera: a0, lam, delta, s, s_m; gust: alpha_psd,
u_eta_rms_ratio), so reverse-mode AD gives all the derivatives in one pass. Reported
quantities, for y = w_tip and phi_tip:

- peak: max over the azimuth grid of sigma_y^2(psi). Its derivative is that of
  sigma_y^2 at the arg-max grid point (envelope theorem: the arg-max is held fixed,
  which is exact where the maximum is attained at one grid point);
- mean: the cycle mean of sigma_y^2(psi).

Raw derivatives d sigma^2/dp (m^2 or rad^2 per SI unit of p) and elasticities
d ln sigma^2 / d ln p = (p / sigma^2) d sigma^2/dp (-; zero for a parameter at 0).
The calibrated blade's EI and K_phi are leaves like any other (the derivative holds
the other leaves fixed, i.e. it does not re-calibrate). Parameters that do not enter
a model (ONERA's for classical-exact; theta0 and u_eta at u_eta = 0) get zero.

A rotor case (``Case.rotor``, docs/model.md "Forward flight") adds the rotor's leaves
(rotor.speed, hub_radius, advance_ratio, inflow_ratio, collective, cyclic, ...); its
stream is the rotor's (``aero.rotor.rotor_flow``: only flow.rho is read), so the
derivatives with respect to flow.u0, mu, omega and theta0 are zero there. In the
rotationally sampled field (onera-exact only) the field's leaves (rotor.sigma_w,
length_scale) are in too, on the grid of the run, and Blade.R and Rotor.hub_radius move
the field sampling's radii too (the Bessel table to first order: ``periodic.rotational``).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np

from ..compiled import jitted
from ..systems.build import excitation, rotor_case
from ..checks import choice
from ..errors import InputError
from ..periodic.stepcount import periodic_grid
from ..periodic.exact import (
    classical_exact_variance,
    classical_bin_plan,
    classical_variance_curves,
    onera_exact_variance,
    onera_variance_curves,
)
from ..periodic.rotational import (
    DEFAULT_BATCH,
    check_rotational_resources,
    onera_rotational_variance,
    rotational_plan,
    rotational_variance_curves,
)

__all__ = ["METHODS", "variance_summary", "hill_bins", "sensitivities", "leaf_names"]


#: Memory and work of the reverse-mode Jacobian over the variance's own estimate
#: (``periodic.stepcount.periodic_grid``): measured, `jaxblade sensitivity --method
#: classical-exact --bins 40 --azimuth-bins 20` peaked at 1.29 GB RSS (0.18 GB of it
#: the import) where the variance's estimate is 46.7 MB: 23.8x.
DERIVATIVE_FACTOR = 24.0

#: method -> (its pure variance curves, its checked host-side variance).
_METHOD_FUNCTIONS = {
    "onera-exact": (onera_variance_curves, onera_exact_variance),
    "classical-exact": (classical_variance_curves, classical_exact_variance),
}
METHODS = tuple(_METHOD_FUNCTIONS)


def _method(method):
    return _METHOD_FUNCTIONS[choice("method", method, METHODS)]


def variance_summary(case, method: str = "onera-exact", *, n_azimuth: int = 100, hill_bins: tuple = ()):
    """(4,) array: [peak var_w (m^2), mean var_w (m^2), peak var_phi (rad^2),
    mean var_phi (rad^2)]. Differentiable (peak: envelope theorem, see module doc).
    hill_bins (classical-exact, static): ((bin, ...), n_harmonics), the bins solved by
    harmonic balance (``periodic.exact.classical_bin_plan``); () none."""
    kw = dict(hill_bins=hill_bins[0], n_harmonics=hill_bins[1]) if hill_bins else {}
    return _summary(_method(method)[0](case, n_azimuth=n_azimuth, **kw))


SUMMARY_NAMES = ("peak_var_w", "mean_var_w", "peak_var_phi", "mean_var_phi")


def leaf_names(case):
    """'blade.EI', 'flow.u0', ... for the physical leaves of a Case, in tree order."""
    paths = jax.tree_util.tree_flatten_with_path(case)[0]
    return [".".join(str(getattr(k, "name", k)) for k in path) for path, _ in paths]


def _float_case(case):
    return jax.tree.map(lambda x: jnp.asarray(x, dtype=jnp.float64), case)


def _value_and_jacrev(f, case):
    """(f(case) (4,), d f / d case: a Case-shaped pytree of (4, ...) arrays), one reverse
    pass: ``jax.jacrev``'s Jacobian, with the values its forward pass computes anyway."""
    y, pullback = jax.vjp(f, case)
    return y, jax.vmap(pullback)(jnp.eye(y.shape[0], dtype=y.dtype))[0]


def _summary_jacobian(case, method: str = "onera-exact", *, n_azimuth: int = 100, hill_bins: tuple = ()):
    """(:func:`variance_summary`, its derivative w.r.t. the case) (``_value_and_jacrev``)."""
    return _value_and_jacrev(functools.partial(variance_summary, method=method, n_azimuth=n_azimuth,
                                               hill_bins=hill_bins), case)


def _summary(v):
    vw, vp = v["var_w"], v["var_phi"]
    return jnp.stack([jnp.max(vw), jnp.mean(vw), jnp.max(vp), jnp.mean(vp)])


def _rotational_summary(case, H, dH, **kw):
    """:func:`variance_summary` of the rotationally sampled field
    (``periodic.rotational.rotational_variance_curves``; kw: its plan and grid)."""
    return _summary(rotational_variance_curves(case, H, dH, **kw))


def rotational_summary_program(plan, n_azimuth: int, steps_per_azimuth: int):
    """The compiled summary of the rotationally sampled field on the plan and grid of
    :func:`sensitivities`' values, ``(case, H, dH) -> (4,)`` (one program per plan and
    grid; the case, float64 leaves, an argument): for a caller's central differences
    (the variance itself replans the field's shells at each case)."""
    return jitted(_rotational_summary, plan=plan, n_azimuth=n_azimuth, steps_per_azimuth=steps_per_azimuth)


def _rotational_jacobian(case, H, dH, **kw):
    return _value_and_jacrev(lambda c: _rotational_summary(c, H, dH, **kw), case)


def hill_bins(case, method: str, n_azimuth: int) -> tuple:
    """The bins the checked classical-exact variance of ``case`` solves by harmonic
    balance, as (bins, n_harmonics) (``periodic.exact.classical_bin_plan``); () for none
    and for the other methods."""
    if method != "classical-exact":
        return ()
    plan = classical_bin_plan(case, n_azimuth=n_azimuth)
    return (plan["hill_bins"], plan["n_harmonics"]) if plan["hill_bins"] else ()


def _gust_bins_path(case, method, n_azimuth, say):
    """(float case, values, jacobian) of a case in the gust bins: what the derivatives
    need checked first, then the checked variance (stability), the values, the gradients."""
    # what the derivatives need first (issue 29: a run took 20 GB with no refusal), then
    # bad input and stability, host-side (the checked variance raises)
    _method(method)
    periodic_grid(rotor_case(case), n_azimuth, derivatives=DERIVATIVE_FACTOR,
                  state_size=2 * case.sizes.n_dof if method == "classical-exact" else None)
    _method(method)[1](case, n_azimuth=n_azimuth)
    say(1, 2)
    fc = _float_case(case)
    hill = hill_bins(case, method, n_azimuth)
    vals, jac = jax.block_until_ready(jitted(_summary_jacobian, method=method, n_azimuth=n_azimuth,
                                             hill_bins=hill)(fc))
    say(2, 2)
    return fc, np.asarray(vals), jac


def _field_path(case, method, n_azimuth, say):
    """(float case, values, jacobian) of a rotor case in the rotationally sampled field
    (onera-exact only), on the plan and step grid that ``onera-exact`` takes for it
    (checked and stable first)."""
    _method(method)
    if method != "onera-exact":
        raise InputError("method", method, "onera-exact for a rotor case in the rotationally sampled field")
    out = _rotational(case, n_azimuth)
    say(1, 1)
    return out


def _rotational(case, n_azimuth):
    """(float case, values, jacobian) of a rotor case in the rotationally sampled field, on the plan
    and step grid that ``onera-exact`` takes for it (checked and stable first)."""
    r = onera_rotational_variance(case, n_azimuth=n_azimuth)
    rc = _float_case(rotor_case(case))
    plan = rotational_plan(rotor_case(case), memory_time_s=r.info["rotational"]["memory_time_s"])
    kw = dict(plan=plan, n_azimuth=n_azimuth, steps_per_azimuth=r.info["steps_per_cycle"] // n_azimuth)
    check_rotational_resources(rc, plan, n_azimuth, kw["steps_per_azimuth"], DEFAULT_BATCH, reverse=True)
    H, dH = jnp.asarray(plan.H), jnp.asarray(plan.dH)
    vals, jac = jitted(_rotational_jacobian, **kw)(rc, H, dH)
    return rc, np.asarray(vals), jac


def sensitivities(case, method: str = "onera-exact", *, n_azimuth: int = 100, progress=None):
    """Value and gradient of :func:`variance_summary` w.r.t. every leaf.

    Returns dict(values={name: float}, parameters={leaf: float},
    derivatives={summary: {leaf: d/dp}}, elasticities={summary: {leaf: dln/dln p}}).
    Checks stability first (UnstableSystemError if the system has no variance).
    progress: None or progress(done, total), called after each of the two stages
    (the checked variance, the values with their gradients; one for the rotational field).
    """
    say = progress or (lambda done, total: None)
    fc, vals, jac = excitation(case).choose(bins=_gust_bins_path, field=_field_path)(case, method, n_azimuth, say)
    # a table (a blade's station values) gives one entry per station: 'blade.EI[0]', ...
    names, leaves, jl = [], [], []
    for n, x, j in zip(leaf_names(fc), jax.tree.leaves(fc), jax.tree.leaves(jac)):
        x, j = np.asarray(x), np.asarray(j).reshape(len(SUMMARY_NAMES), -1)
        names += [n] if x.ndim == 0 else [f"{n}[{k}]" for k in range(x.size)]
        leaves += x.ravel().tolist()
        jl += list(j.T)
    out = dict(values=dict(zip(SUMMARY_NAMES, vals.tolist())), parameters=dict(zip(names, leaves)),
               derivatives={}, elasticities={})
    for i, s in enumerate(SUMMARY_NAMES):
        d = {n: float(j[i]) for n, j in zip(names, jl)}
        out["derivatives"][s] = d
        out["elasticities"][s] = {n: (float(p * d[n] / vals[i]) if vals[i] != 0 else 0.0)
                                  for n, p in zip(names, leaves)}
    return out

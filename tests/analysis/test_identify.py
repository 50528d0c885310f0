"""Identification of the ONERA coefficients (jaxblade.analysis.identify, ``jaxblade fit-onera``)."""

import dataclasses
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade.aero.stall import stall_model
from jaxblade.analysis import identify as I
from jaxblade.analysis.stall import stall_loop
from jaxblade.cli.main import main
from jaxblade.errors import InputError
from jaxblade.params import Onera, StallBreakPoint

from ..compiles import compiles


SMALL_LIFT = dict(k_omega=[0.1, 0.4, 1.0], mu=[0.1, 0.3], n_steps=64)


@pytest.fixture(scope="module")
def lift_problem():
    return I.make_problem("lift", fit=("lam", "a0", "s"), **SMALL_LIFT)


def _self_made(problem, true):
    """The same problem with a target that the ONERA model itself produced."""
    return dataclasses.replace(problem, target=np.asarray(problem.model(true)))


@pytest.mark.slow
def test_recovers_lift_coefficients_from_onera_made_cycles(lift_problem):
    assert lift_problem.info["normalize"] == "paper"
    true = Onera(lam=0.5, a0=6.2, s=4.0)
    res = I.fit_onera(_self_made(lift_problem, true), ("lam", "a0", "s"))  # starts at 0.15, 5.9, 5.16
    assert res.converged and res.loss < 1e-16  # rms misfit 1e-8 of L/L0 ~ 1
    for n in ("lam", "a0", "s"):
        assert res.values[n] == pytest.approx(getattr(true, n), rel=1e-6)
    assert res.history[0] > 1e6 * res.loss and len(res.history) == res.iterations


@pytest.mark.slow
@pytest.mark.parametrize("target,fit,true", [
    ("wagner", ("lam", "delta"), Onera(lam=0.3, delta=2.0)),
    ("kussner", ("lam",), Onera(lam=0.6)),
    ("theodorsen", ("lam",), Onera(lam=0.05)),
])
def test_recovers_step_and_frequency_coefficients(target, fit, true):
    p = _self_made(I.make_problem(target, n_tau=100), true)
    res = I.fit_onera(p, fit)
    assert res.converged
    for n in fit:
        assert res.values[n] == pytest.approx(getattr(true, n), rel=1e-6)


def test_gradient_through_the_scan_matches_finite_differences(lift_problem):
    names = ("lam", "a0", "s")
    f = I.loss_function(lift_problem, names, Onera())
    z = jnp.array([0.3, -0.2, 0.4])
    g = np.asarray(jax.grad(f)(z))
    h = 1e-5
    fd = np.array([(float(f(z + h * e)) - float(f(z - h * e))) / (2 * h) for e in np.eye(3)])
    # central differences: truncation ~ h^2 f''' ; the loss is O(1e-3) and smooth
    np.testing.assert_allclose(g, fd, rtol=1e-6, atol=1e-12)


def test_a_target_it_cannot_fit_ends_with_its_loss():
    # one exponential cannot be Kussner's sqrt(s) start: a loss remains, reported, no error
    res = I.fit_onera(I.make_problem("kussner", n_tau=100), ("lam",))
    assert np.isfinite(res.loss) and res.loss > 1e-4 and res.loss < res.loss_start
    assert res.converged and 0.01 < res.values["lam"] < 2.0
    # stopped early: not converged, the loss still reported
    res1 = I.fit_onera(I.make_problem("theodorsen"), ("lam",), max_iter=1)
    assert not res1.converged and res1.iterations == 1 and np.isfinite(res1.loss)


def test_paper_claim_wagner_prefers_015_over_03_with_delta():
    # Fig. 6a: with delta = 3.245 the ONERA pitch step at lambda = 0.15 is close to Wagner
    p = I.make_problem("wagner", n_tau=100)
    assert float(p.loss(Onera(lam=0.15))) < float(p.loss(Onera(lam=0.3)))


def test_reparametrization_keeps_bounds():
    for n, (lo, hi) in I.BOUNDS.items():
        z = jnp.array([-800.0, -5.0, 0.0, 5.0, 800.0])
        v = np.asarray(I.to_physical(z, (lo, hi)))
        assert np.all(v >= lo) and np.all(v <= hi) and np.all(np.diff(v) >= 0)
        mid = 0.5 * (lo + hi)
        assert float(I.to_physical(I.to_unconstrained(mid, (lo, hi)), (lo, hi))) == pytest.approx(mid)


def test_bad_input():
    p = I.make_problem("theodorsen")
    with pytest.raises(InputError, match="fit"):
        I.fit_onera(p, ("delta",))
    with pytest.raises(InputError, match="fit"):
        I.fit_onera(p, ())
    with pytest.raises(InputError, match="start.lam"):
        I.fit_onera(p, ("lam",), Onera(lam=5.0))
    with pytest.raises(InputError, match="target"):
        I.make_problem("drag")
    with pytest.raises(InputError, match="normalize"):
        I.make_problem("lift", fit=("a0",), normalize="own")
    for kw, name in ((dict(u0=-1.0), "u0"), (dict(mu=[0.1, 1.0]), "mu"), (dict(k_omega=[0.0, 0.5]), "k_omega"),
                     (dict(n_steps=4), "n_steps")):
        with pytest.raises(InputError, match=name):
            I.make_problem("lift", **kw)
    with pytest.raises(InputError, match="tau_max"):
        I.make_problem("wagner", tau_max=0.0)
    with pytest.raises(InputError, match="n_tau"):
        I.make_problem("kussner", n_tau=0)
    for band in ((1.0, 0.5), (0.0, 1.0), (0.1,)):
        with pytest.raises(InputError, match="k_band"):
            I.make_problem("theodorsen", k_band=band)
    with pytest.raises(InputError, match="max_iter"):
        I.fit_onera(p, ("lam",), max_iter=0)


@pytest.mark.parametrize("call,name,value", [
    (lambda p: I.fit_onera(p, None), "fit", None),
    (lambda p: I.fit_onera(p, 3), "fit", 3),
    (lambda p: I.fit_onera(p, ("lam",), start=3), "start", 3),
    (lambda p: I.fit_onera("theodorsen", ("lam",)), "problem", "theodorsen"),
    (lambda p: I.make_problem("theodorsen", k_omega=True), "k_omega", True),
    (lambda p: I.make_problem("wagner", mu=True), "mu", True),
    (lambda p: I.make_problem("lift", fit=None), "fit", None),
])
def test_bad_input_is_an_input_error_naming_it(call, name, value):
    with pytest.raises(InputError) as e:
        call(I.make_problem("theodorsen", n_k=8))
    assert e.value.name == name and e.value.value == value and e.value.allowed


@pytest.mark.slow
def test_a_new_problem_of_the_same_sizes_compiles_nothing():
    """The step is compiled once per (curve, sizes, names): new axis values (so new
    target values) and a new start reuse it."""
    I.fit_onera(I.make_problem("theodorsen", k_band=(0.05, 1.0), n_k=8), ("lam",), max_iter=5)
    with compiles() as n:
        r = I.fit_onera(I.make_problem("theodorsen", k_band=(0.1, 1.2), n_k=8), ("lam",), Onera(lam=0.3), max_iter=5)
    assert n() == 0, f"{n()} compilation(s) on the second fit"
    assert r.fitted_curve.shape == (8,) and r.iterations <= 5


def test_cli_fit_onera(tmp_path, capsys):
    png = tmp_path / "fit.png"
    assert main(["fit-onera", "--target", "theodorsen", "--k-band", "0.05,1", "--plot", str(png), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("lambda_l", "loss", "iterations", "converged", "history", "paper_lambda_l"):
        assert key in out
    assert out["converged"] and 0.01 < out["lambda_l"] < 2.0
    assert png.exists() and png.stat().st_size > 1000
    assert main(["fit-onera", "--target", "wagner", "--fit", "lambda,s"]) == 2
    assert "not allowed" in capsys.readouterr().err
    assert main(["fit-onera", "--fit", "lambda,gamma"]) == 2


# --- the stall coefficients (fit_stall) -----------------------------------------------

DEG = np.pi / 180.0
LOOP = dict(k=0.1, alpha_m=10.0 * DEG, alpha_a=8.0 * DEG, n_steps=256)  # 10 +- 8 deg through a 12 deg break


def _quoted_stall(**overrides):
    return stall_model(Onera(), StallBreakPoint(12.0 * DEG, -1.0), overrides=overrides)


@pytest.mark.slow
def test_fit_stall_recovers_the_coefficients_of_its_target_loop():
    """A loop made with the quoted NACA 0012 lift set (r0, a0, e2 = 0.20, 0.25, -0.07),
    fitted from a start 25 %, 24 %, 29 % off. Slow (~40 s on 2 cores): optax's L-BFGS
    step with its zoom line search compiles the reverse-mode scan of the loop (~20 s),
    then ~18 iterations at ~0.5 s each (12 cycles of 256 RK4 steps per evaluation; fewer
    cycles would not settle the start's slowest rate a0/2 below 1e-24).

    The target is the model's own loop on the same grid, so the minimum is exact: the
    fit stops at |grad| < 1e-10 in z (loss ~1e-20, the values within ~1e-9 relative);
    1e-6 is the convergence test's margin, not a tolerance of the physics."""
    true = stall_loop(_quoted_stall(), **LOOP)
    start = _quoted_stall(r0=0.25, a0=0.19, e2=-0.09)
    res = I.fit_stall(true.t, true.cl, start, fit=("r0", "a0", "e2"), **LOOP)
    assert res.converged and res.info["settle"]["settled"]
    for n, v in (("r0", 0.20), ("a0", 0.25), ("e2", -0.07)):
        assert res.values[n] == pytest.approx(v, rel=1e-6)
    assert res.loss < 1e-16 < 1e-2 < res.loss_start
    # the line search's sufficient decrease: every iteration lowers the loss
    assert np.all(np.diff(res.history) < 0) and len(res.history) == res.iterations
    np.testing.assert_allclose(res.fitted_curve[0], true.cl, atol=1e-8)
    assert float(res.stall.lift.coefficients.r2) == 0.10  # not fitted: the start's


@pytest.mark.parametrize("kw,name", [
    (dict(fit=("r0", "gamma")), "fit"), (dict(fit=()), "fit"), (dict(fit=("r0", "r0")), "fit"),
    (dict(fit=("moment.r0",)), "fit"), (dict(start=Onera()), "start"), (dict(cm=np.zeros(8)), "cm"),
    (dict(cl=np.zeros(7)), "cl"), (dict(t=np.full(8, np.nan)), "t"), (dict(max_iter=0), "max_iter"),
    (dict(start="quoted"), "start"),
])
def test_fit_stall_bad_input_is_an_input_error_naming_it(kw, name):
    """Refused on the host, before the loop is compiled."""
    args = dict(t=np.linspace(0.0, 0.1, 8), cl=np.zeros(8), start=_quoted_stall(), fit=("r0",), **LOOP)
    args.update(kw)
    with pytest.raises(InputError) as e:
        I.fit_stall(args.pop("t"), args.pop("cl"), args.pop("start"), **args)
    assert e.value.name == name and e.value.allowed
    with pytest.raises(InputError, match="start.a0"):
        I.fit_stall(np.linspace(0.0, 0.1, 8), np.zeros(8), _quoted_stall(a0=1.5), fit=("a0",), **LOOP)

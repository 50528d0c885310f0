"""Speed of the Monte Carlo through stall: ns per realization-step of the stall kernel
beside the linear kernels and beside two host-side integrations of the same system.

    PYTHONPATH=$PWD python benchmarks/bench_stall.py [--out benchmarks/results/bench_stall.json]

The smallest paper blade (2 flap, 1 torsion mode, 2 elements; 8 linear + 8 stall
states), theta0 = 10 deg, 400 x the paper's PSD, break point 12 deg, dt = 1/3200 s:

- ``stall_rk4_kernel``: ``mc.kernel.rk4_lanes`` of the StallSystem, one lane batch of
  128 realizations (jit, timed after compiling, around ``block_until_ready``);
- ``linear_rk4_kernel``: the same kernel on the linear system (same grid and inputs);
- ``linear_lifted_kernel``: the u_eta = 0 linear kernel (exact maps, lifted blocks);
- ``numpy_rk4_loop``: RK4 in a Python loop over the steps on the host (NumPy states),
  the stall right-hand side the package's ``StallSystem.rhs`` jitted once and called
  per stage (what a user scripting the loop around the model would write);
- ``scipy_solve_ivp``: ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-6, atol 1e-12)
  of one realization, the same jitted right-hand side, the inputs held at the nearest
  RK4 half-step.

Each row: seconds, realization-steps (for solve_ivp: realizations x the 1/3200 s
steps of its interval), ns per realization-step. One run: a timing, not an assertion.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time
from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np
from scipy.integrate import solve_ivp

from jaxblade.mc.kernel import LANES, lifted_lanes, make_plan, rk4_inputs, rk4_lanes, run_grid
from jaxblade.params import Case, Gust, Sizes, StallBreakPoint
from jaxblade.aero.stall import stall_model
from jaxblade.structure.calibrate import default_blade

HERE = os.path.dirname(os.path.abspath(__file__))
DEG = math.pi / 180.0
SIZES = Sizes(n_flap=2, n_torsion=1, n_elements=2)
DT = 1.0 / 3200.0


def _timed(fn, repeats=3):
    fn()  # compile / warm
    best = math.inf
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def _inputs(plan, r, J):
    """U, Udot (m/s, m/s^2) and theta0 + alpha_G (rad) of realizations r at the half-steps
    0..J-1, (J, B) each, as NumPy: the kernel's own tables."""
    def tabs(pl, rr):
        sh, ih = rk4_inputs(pl, rr)
        js = jnp.arange(J)
        U, Ud = jax.vmap(sh)(js)
        return U, Ud, jax.vmap(ih)(js)

    return tuple(np.asarray(v) for v in jax.jit(tabs)(plan, r))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=0.5, help="kernel record length, s")
    p.add_argument("--loop-steps", type=int, default=400, help="steps of the host RK4 loop")
    p.add_argument("--ivp-time", type=float, default=0.05, help="solve_ivp interval, s")
    p.add_argument("--out", default=os.path.join(HERE, "results", "bench_stall.json"))
    a = p.parse_args(argv)
    c = Case(blade=default_blade(sizes=SIZES), sizes=SIZES)
    c = replace(c, flow=replace(c.flow, theta0=10 * DEG), gust=Gust(alpha_psd=400 * c.gust.alpha_psd))
    stall = stall_model(c.onera, StallBreakPoint(12 * DEG, 0.0))
    grid = run_grid(c, DT, a.duration, half_steps=True)
    plan, run = make_plan(c, grid, seed=0, settle_time=grid.T, stall=stall)
    r = jnp.arange(LANES, dtype=jnp.uint32)
    w = jnp.ones(LANES)
    steps = grid.P * grid.n_cycles
    rows = []

    def row(name, seconds, rs, note=""):
        rows.append(dict(name=name, seconds=seconds, realization_steps=rs, ns_per_realization_step=1e9 * seconds / rs,
                         note=note))
        print(f"{name:24s} {seconds:9.4f} s  {rs:10d} realization-steps  {1e9 * seconds / rs:10.1f} ns", flush=True)

    k = jax.jit(rk4_lanes)
    row("stall_rk4_kernel", _timed(lambda: jax.block_until_ready(k(plan, r, w))), LANES * steps)
    lin = replace(plan, system=plan.system.linear)
    row("linear_rk4_kernel", _timed(lambda: jax.block_until_ready(k(lin, r, w))), LANES * steps)
    grid800 = run_grid(c, 1.0 / 800.0, a.duration)
    lplan, _ = make_plan(c, grid800, seed=0, settle_time=grid800.T)
    kl = jax.jit(lifted_lanes)
    row("linear_lifted_kernel", _timed(lambda: jax.block_until_ready(kl(lplan, r, w))),
        LANES * grid800.P * grid800.n_cycles, "dt = 1/800 s (the linear Monte Carlo's step; no stall bound)")

    sys_ = plan.system
    U_all, Ud_all, u_all = _inputs(plan, r, 2 * a.loop_steps + 1)
    f = jax.jit(sys_.rhs)

    def numpy_loop():
        x = np.zeros((LANES, sys_.layout.n))
        for s in range(a.loop_steps):
            j = 2 * s
            k1 = np.asarray(f(x, u_all[j], U_all[j], Ud_all[j]))
            k2 = np.asarray(f(x + 0.5 * DT * k1, u_all[j + 1], U_all[j + 1], Ud_all[j + 1]))
            k3 = np.asarray(f(x + 0.5 * DT * k2, u_all[j + 1], U_all[j + 1], Ud_all[j + 1]))
            k4 = np.asarray(f(x + DT * k3, u_all[j + 2], U_all[j + 2], Ud_all[j + 2]))
            x = x + DT / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        return x

    row("numpy_rk4_loop", _timed(numpy_loop, repeats=1), LANES * a.loop_steps, "host loop, jitted rhs per stage")

    n_ivp = int(round(a.ivp_time / DT))
    U1, Ud1, u1 = _inputs(plan, r[:1], 2 * n_ivp + 1)

    def g(t, x):
        j = min(int(round(2 * t / DT)), 2 * n_ivp)
        return np.asarray(f(x[None, :], u1[j], U1[j], Ud1[j]))[0]

    def ivp():
        return solve_ivp(g, (0.0, n_ivp * DT), np.zeros(sys_.layout.n), method="RK45", rtol=1e-6, atol=1e-12)

    sol = ivp()
    row("scipy_solve_ivp", _timed(ivp, repeats=1), n_ivp, f"RK45, rtol 1e-6; {sol.nfev} rhs calls for one realization")
    out = dict(system="smallest paper blade through stall (8 linear + 8 stall states), theta0 10 deg, 400 x PSD",
               dt_s=DT, lanes=LANES, host=platform.processor() or platform.machine(), cpus=os.cpu_count(),
               jax=jax.__version__, rows=rows)
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    with open(a.out, "w") as fh:
        json.dump(out, fh, indent=1)
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

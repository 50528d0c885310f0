"""Not slower: two checkouts of jaxblade timed side by side in one run (issue 28).

A restructuring must not make anything slower. This times the same work on two trees
(the commit before and the commit after, e.g. ``git worktree add /tmp/before <commit>``),
alternating between them so that both see the same machine load, and prints the ratio
after / before for each job:

- **warm exact methods**: ``jaxblade.variance`` on the paper's case by classical-tf,
  classical-exact and onera-exact (the second call in one process: the compiled
  program reused);
- **Monte Carlo per realization-step**: onera-mc, warm, divided by realizations x steps;
- **rotor examples**: onera-exact on examples/rotor_blade.toml (body-fixed gust, forward
  flight) and examples/rotor_rotational.toml (rotationally sampled field), each with 2 flap
  + 1 torsion modes and 2 ONERA elements, 12 azimuths, warm;
- **every command's second call**: ``python -m jaxblade <command>`` as a subprocess, the
  second of two calls with one cache directory per tree (what a user waits for the second
  time);
- **stiff step maps** (``--only stiff``, not in the default): the Magnus-4 maps of 4 steps
  of 1/800 s (``integrate.discretize.discretize_periodic``) of the paper's blade with a
  stiff ONERA lag (Onera.lam 2e3 and 2e4: 4096 and 65536 substeps a step), warm;
- **first calls** (``--only first``, not in the default): the commands of ``FIRST`` as a
  subprocess on a fresh, empty cache each time (what a user waits for the first time:
  the compiles).

Each number is the minimum over ``--repeat`` alternations (the least disturbed run).
Results go to benchmarks/results/compare_trees.json, or ``--out`` (both trees' commits, the
load average before and after, every time and ratio).

    python benchmarks/compare_trees.py BEFORE_TREE AFTER_TREE [--repeat 3] [--only exact,cli,first] [--out FILE]

One tree given twice with ``--before-env NAME=VALUE`` / ``--after-env NAME=VALUE`` compares a
setting instead (e.g. an ``XLA_FLAGS`` value) on the same code.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

OUT = Path(__file__).resolve().parent / "results" / "compare_trees.json"

#: in-process jobs: name -> Python source that prints the warm seconds (and the work size)
_CHILD = r"""
import dataclasses, json, sys, time
import jaxblade as jb
job = sys.argv[1]
def warm(fn):
    fn()
    best = float("inf")
    for _ in range(3):
        t = time.perf_counter(); fn(); best = min(best, time.perf_counter() - t)
    return best
if job.startswith("exact:"):
    method = job.split(":", 1)[1]
    case = jb.default_case()
    print(json.dumps({"s": warm(lambda: jb.variance(case, method))}))
elif job == "mc":
    case = jb.default_case(n_flap=2, n_torsion=1, n_elements=2, n_bins=8)
    opts = dict(realizations=64, duration=5.0, dt=1 / 800, azimuth_bins=20, seed=1)
    s = warm(lambda: jb.variance(case, "onera-mc", **opts))
    steps = round(opts["duration"] / opts["dt"])
    print(json.dumps({"s": s, "ns_per_realization_step": s / (opts["realizations"] * steps) * 1e9}))
elif job.startswith("rotor:"):
    path = job.split(":", 1)[1]
    case = jb.load_case(path)
    case = dataclasses.replace(case, sizes=dataclasses.replace(case.sizes, n_flap=2, n_torsion=1, n_elements=2))
    print(json.dumps({"s": warm(lambda: jb.variance(case, "onera-exact", n_azimuth=12))}))
elif job.startswith("stiff:"):
    import jax, math
    from jaxblade.integrate.discretize import discretize_periodic, magnus_substeps
    from jaxblade.integrate.timegrid import highest_frequency_hz
    from jaxblade.systems.build import onera_system
    case = jb.default_case()
    case = dataclasses.replace(case, onera=dataclasses.replace(case.onera, lam=float(job.split(":", 1)[1])))
    system, dt = onera_system(case), 1 / 800
    sub = magnus_substeps(dt, 2 * math.pi * highest_frequency_hz(case)[0])
    disc = jax.jit(discretize_periodic, static_argnums=(3, 4))
    print(json.dumps({"s": warm(lambda: jax.block_until_ready(disc(system, case.flow, dt, 4, sub))),
                      "substeps": sub}))
"""

IN_PROCESS = {
    "warm classical-tf (paper)": "exact:classical-tf",
    "warm classical-exact (paper)": "exact:classical-exact",
    "warm onera-exact (paper)": "exact:onera-exact",
    "onera-mc per realization-step": "mc",
    "warm onera-exact (rotor_blade.toml)": "rotor:examples/rotor_blade.toml",
    "warm onera-exact (rotor_rotational.toml)": "rotor:examples/rotor_rotational.toml",
}
#: the stiff step maps (group "stiff"): name -> job
STIFF = {
    "warm stiff step maps (lam 2e3)": "stiff:2e3",
    "warm stiff step maps (lam 2e4)": "stiff:2e4",
}
CLI = {
    "modes": ["modes"],
    "lift": ["lift"],
    # (the paper's blade with the ONERA model exits 3 on defaults since issue 29: its flap
    # branch is undamped at u_min = 0.5 m/s without structural damping)
    "flutter": ["flutter", "--model", "classical"],
    "fan": ["fan", "--speeds", "0", "20"],
    "gust": ["gust"],
    "variance classical-tf": ["variance", "--method", "classical-tf"],
    "variance classical-exact": ["variance", "--method", "classical-exact"],
    "variance onera-exact": ["variance", "--method", "onera-exact"],
    "stall": ["stall", "--alpha-stall-deg", "12", "--post-stall-slope", "-1"],
}


#: first-call jobs (group "first"): name -> the command's arguments, each run on an empty cache
FIRST = {
    "sensitivity classical-exact (my_wing)": ["sensitivity", "--method", "classical-exact", "--case",
                                              "examples/my_wing.toml", "--bins", "2", "--azimuth-bins", "8"],
    "sensitivity onera-exact (paper)": ["sensitivity", "--method", "onera-exact", "--bins", "8",
                                        "--azimuth-bins", "20"],
    "variance classical-exact (paper)": ["variance", "--method", "classical-exact"],
    "variance onera-exact (paper)": ["variance", "--method", "onera-exact"],
    "variance classical-tf (paper)": ["variance", "--method", "classical-tf"],
}


def _env(tree: Path, cache: Path, extra: dict) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), XDG_CACHE_HOME=str(cache))
    for k in ("JAXBLADE_NO_CACHE", "JAX_COMPILATION_CACHE_DIR", "JAXBLADE_NO_PROGRAM_CACHE"):
        env.pop(k, None)
    return {**env, **extra}


def _run(cmd, tree: Path, cache: Path, extra: dict) -> tuple[float, str]:
    t = time.perf_counter()
    r = subprocess.run(cmd, cwd=tree, env=_env(tree, cache, extra), capture_output=True, text=True, timeout=900)
    dt = time.perf_counter() - t
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} in {tree} exited {r.returncode}:\n{r.stderr[-2000:]}")
    return dt, r.stdout


def _commit(tree: Path) -> str:
    return subprocess.run(["git", "-C", str(tree), "rev-parse", "--short", "HEAD"], capture_output=True,
                          text=True).stdout.strip()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("before", type=Path)
    p.add_argument("after", type=Path)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--only", default="exact,cli",
                   help="comma list of job groups: exact (in-process), cli (second calls), first (first calls), "
                        "stiff (stiff step maps)")
    p.add_argument("--out", type=Path, default=OUT, help=f"the results file (default {OUT.relative_to(OUT.parents[2])})")
    for side in ("before", "after"):
        p.add_argument(f"--{side}-env", action="append", default=[], metavar="NAME=VALUE",
                       help=f"an environment variable for the {side} side's processes (repeatable): one tree "
                            f"given twice compares a setting, e.g. --{side}-env XLA_FLAGS=...")
    a = p.parse_args(argv)
    trees = {"before": a.before.resolve(), "after": a.after.resolve()}
    envs = {k: dict(e.split("=", 1) for e in getattr(a, f"{k}_env")) for k in trees}
    groups = set(a.only.split(","))
    caches = {k: Path(tempfile.mkdtemp(prefix=f"cmp_{k}_")) for k in trees}
    rows: dict[str, dict[str, list[float]]] = {}
    extra: dict[str, dict] = {}
    load0 = os.getloadavg()
    for _ in range(a.repeat):
        jobs = {**(IN_PROCESS if "exact" in groups else {}), **(STIFF if "stiff" in groups else {})}
        for name, job in jobs.items():
            for k, tree in trees.items():
                _, out = _run([sys.executable, "-c", _CHILD, job], tree, caches[k], envs[k])
                d = json.loads(out.strip().splitlines()[-1])
                rows.setdefault(name, {}).setdefault(k, []).append(d["s"])
                if "ns_per_realization_step" in d:
                    extra.setdefault(name, {}).setdefault(k, []).append(d["ns_per_realization_step"])
        if "cli" in groups:
            for name, args in CLI.items():
                for k, tree in trees.items():
                    cmd = [sys.executable, "-m", "jaxblade", *args]
                    _run(cmd, tree, caches[k], envs[k])  # the first call fills this side's caches
                    rows.setdefault(f"second call: jaxblade {name}", {}).setdefault(k, []).append(
                        _run(cmd, tree, caches[k], envs[k])[0])
        if "first" in groups:
            for name, args in FIRST.items():
                for k, tree in trees.items():
                    fresh = Path(tempfile.mkdtemp(prefix=f"cmp_{k}_first_"))
                    rows.setdefault(f"first call: jaxblade {name}", {}).setdefault(k, []).append(
                        _run([sys.executable, "-m", "jaxblade", *args], tree, fresh, envs[k])[0])
                    shutil.rmtree(fresh, ignore_errors=True)
    result = {"trees": {k: {"path": str(t), "commit": _commit(t), "env": envs[k]} for k, t in trees.items()},
              "load_average_before": load0, "load_average_after": os.getloadavg(), "repeat": a.repeat,
              "jobs": {n: {"before_s": min(r["before"]), "after_s": min(r["after"]),
                           "ratio_after_to_before": min(r["after"]) / min(r["before"]),
                           **({"ns_per_realization_step": {k: min(v) for k, v in extra[n].items()}}
                              if n in extra else {})} for n, r in rows.items()}}
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"before {result['trees']['before']['commit']}, after {result['trees']['after']['commit']}; "
          f"load {load0[0]:.2f} -> {result['load_average_after'][0]:.2f}; minimum of {a.repeat}")
    print("| job | before (s) | after (s) | after / before |")
    print("|---|---|---|---|")
    for n, r in result["jobs"].items():
        print(f"| {n} | {r['before_s']:.4f} | {r['after_s']:.4f} | {r['ratio_after_to_before']:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

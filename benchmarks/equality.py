"""The equality script: every number of jaxblade at small sizes, to an .npz, and a comparison of two.

A restructuring must not move a number (issue 28: bit-identical, else within 1e-12
relative). Run this on the commit before and the commit after, then compare:

    PYTHONPATH=$PWD python benchmarks/equality.py --out /tmp/eq_before.npz     # on the old commit
    PYTHONPATH=$PWD python benchmarks/equality.py --out /tmp/eq_after.npz      # on the new one
    python benchmarks/equality.py --compare /tmp/eq_before.npz /tmp/eq_after.npz

It computes the paper's case by every variance method (classical-tf, with and without
u_eta; classical-exact; onera-exact, also with discrete_dt; onera-mc with a fixed seed;
onera-superposed), a body-fixed rotor case (examples/rotor_blade.toml's blade, hover
with forward flight added) and a rotationally sampled rotor case (the paper's blade
rotating, as examples/rotor_rotational.toml) by every method that takes them, the modes,
the fan, the flutter speeds, the rotor's stability sweep and the sensitivities. Sizes are
shrunk (2 flap + 1 torsion modes, 2 ONERA elements, 8 gust bins, 16 azimuth bins, short
Monte Carlo records) so that the whole run takes a few minutes on 2 busy cores. An error
is recorded as its message (so that a refusal that changes is a difference too).
The comparison prints per quantity the max relative difference (|a - b| / max|a|) and
"bit-identical" where the arrays are equal bit for bit; exit code 1 if any quantity
differs by more than --rtol (default 1e-12) or is missing on one side.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import time

import numpy as np

SIZES = dict(n_flap=2, n_torsion=1, n_elements=2)
GRID = dict(n_azimuth=16)
MC = dict(realizations=4, seed=7, dt=1 / 400, duration=2.0, settle_time=0.5)  # (the transient cut short: a record of 2 s)


def _paper():
    import jaxblade as jb

    return jb.default_case(n_bins=8, **SIZES)


def _body_fixed_rotor():
    """examples/rotor_blade.toml's strip (Epps & Chandra) at 750 rpm, with mu_R = 0.1 added
    (forward flight, so that the stream is periodic) and an 8-bin gust spectrum."""
    import jaxblade as jb

    blade = jb.Blade(R=0.9525, b=0.0127, EI=0.63390, GJ=0.91882, m=0.10903, K_m=math.sqrt(5.8850e-6 / 0.10903),
                     K_phi=0.0, e=0.0, a=0.0, g=0.0, root="clamped")
    rotor = jb.Rotor(speed=750.0 * 2 * math.pi / 60, hub_radius=0.0635, advance_ratio=0.1, inflow_ratio=0.03,
                     collective=math.radians(5.0), turbulence="body-fixed", sigma_w=0.5, length_scale=30.0)
    return jb.Case(blade=blade, flow=jb.Flow(u0=20.0, rho=1.225), gust=jb.Gust(n_bins=8, f_hi_hz=40.0),
                   sizes=jb.Sizes(**SIZES), rotor=rotor)


def _rotational_rotor():
    """examples/rotor_rotational.toml: the paper's blade rotating at 8 Hz, mu_R = 0.1, in a
    von Karman field (sigma_w 0.5 m/s, L 30 m) sampled by the moving elements."""
    import jaxblade as jb

    case = _paper()
    rotor = jb.Rotor(speed=2 * math.pi * 8.0, hub_radius=0.0, advance_ratio=0.1, inflow_ratio=0.0,
                     turbulence="rotational", sigma_w=0.5, length_scale=30.0, field_spectrum="von-karman")
    return dataclasses.replace(case, rotor=rotor)


def _result_arrays(prefix, r, out):
    for f in dataclasses.fields(r):
        v = getattr(r, f.name)
        if f.name in ("method", "info") or v is None:
            continue
        out[f"{prefix}.{f.name}"] = np.asarray(v)
    _numbers(prefix + ".info", r.info, out)


def _numbers(prefix, obj, out):
    """The numbers in a nested dict/list/dataclass (JSON-able info, sensitivity dicts)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        obj = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}
    if isinstance(obj, dict):
        for k, v in obj.items():
            _numbers(f"{prefix}.{k}", v, out)
    elif isinstance(obj, (list, tuple)) and obj and all(isinstance(x, (dict, list, tuple, str)) for x in obj):
        for i, v in enumerate(obj):
            _numbers(f"{prefix}.{i}", v, out)
    elif isinstance(obj, str):
        out[prefix] = np.array(obj)
    elif obj is None:
        out[prefix] = np.array("None")
    else:
        try:
            a = np.asarray(obj)
        except Exception:  # noqa: BLE001  (anything not an array: its repr)
            out[prefix] = np.array(repr(obj))
            return
        out[prefix] = a if a.dtype != object else np.array(repr(obj))


def _run(name, fn, out, timings):
    t0 = time.perf_counter()
    try:
        fn(out)
    except Exception as exc:  # noqa: BLE001  (a refusal is a result too)
        out[f"{name}.error"] = np.array(f"{type(exc).__name__}: {exc}")
    timings[name] = time.perf_counter() - t0
    print(f"{name:48s} {timings[name]:8.1f} s", flush=True)


def _save(path, out):
    """np.savez to ``path`` by a rename (a reader never sees half a file)."""
    tmp = path + ".part.npz"
    np.savez(tmp, **out)
    os.replace(tmp, path)


def compute(only=None, path=None) -> dict:
    import jaxblade as jb

    out, timings = {}, {}
    paper = _paper()
    body = _body_fixed_rotor()
    rot = _rotational_rotor()
    ueta = jb.default_case(n_bins=8, u_eta_rms_ratio=0.02, u_eta_bins=10, **SIZES)

    jobs = [
        ("paper.classical-tf", lambda o: _result_arrays("paper.classical-tf", jb.variance(paper, "classical-tf", **GRID), o)),
        ("paper.classical-tf.ueta", lambda o: _result_arrays("paper.classical-tf.ueta", jb.variance(
            ueta, "classical-tf", n_realizations=2, seed=3, **GRID), o)),
        ("paper.classical-exact", lambda o: _result_arrays("paper.classical-exact",
                                                           jb.variance(paper, "classical-exact", **GRID), o)),
        ("paper.classical-exact.magnus4", lambda o: _result_arrays("paper.classical-exact.magnus4", jb.variance(
            paper, "classical-exact", integrator="magnus4", **GRID), o)),
        ("paper.onera-exact", lambda o: _result_arrays("paper.onera-exact", jb.variance(paper, "onera-exact", **GRID), o)),
        ("paper.onera-exact.discrete", lambda o: _result_arrays("paper.onera-exact.discrete", jb.variance(
            paper, "onera-exact", discrete_dt=1 / 400), o)),
        ("paper.onera-exact.ueta", lambda o: _result_arrays("paper.onera-exact.ueta",
                                                            jb.variance(ueta, "onera-exact", **GRID), o)),
        ("paper.onera-mc", lambda o: _result_arrays("paper.onera-mc", jb.variance(paper, "onera-mc", **MC), o)),
        ("paper.onera-mc.ueta", lambda o: _result_arrays("paper.onera-mc.ueta", jb.variance(ueta, "onera-mc", **MC), o)),
        ("paper.onera-superposed", lambda o: _result_arrays("paper.onera-superposed", jb.variance(
            paper, "onera-superposed", groups=2, **MC), o)),
        ("paper.modes", lambda o: _numbers("paper.modes", jb.modes(paper), o)),
        ("paper.flutter.onera", lambda o: _numbers("paper.flutter.onera", jb.flutter(paper, "onera", n_grid=40), o)),
        ("paper.flutter.classical", lambda o: _numbers("paper.flutter.classical",
                                                       jb.flutter(paper, "classical", n_grid=40), o)),
        ("paper.sensitivity.onera", lambda o: _numbers("paper.sensitivity.onera",
                                                       jb.sensitivity(paper, "onera-exact", n_azimuth=16), o)),
        ("paper.sensitivity.classical", lambda o: _numbers("paper.sensitivity.classical",
                                                           jb.sensitivity(paper, "classical-exact", n_azimuth=16), o)),
    ]
    for m in ("classical-tf", "classical-exact", "onera-exact"):
        jobs.append((f"body.{m}", lambda o, m=m: _result_arrays(f"body.{m}", jb.variance(body, m, **GRID), o)))
    # the paper's blade rotating (examples/rotating_paper_blade.toml), body-fixed: a rotor case the classical
    # model holds stable at these sizes (the strip above is not)
    jobs.append(("bodyp.classical-exact", lambda o: _result_arrays("bodyp.classical-exact", jb.variance(
        dataclasses.replace(rot, rotor=dataclasses.replace(rot.rotor, turbulence="body-fixed")), "classical-exact",
        **GRID), o)))
    for m in ("onera-mc", "onera-superposed"):
        jobs.append((f"body.{m}", lambda o, m=m: _result_arrays(f"body.{m}", jb.variance(body, m, **MC), o)))
    jobs += [
        ("body.modes", lambda o: _numbers("body.modes", jb.modes(body), o)),
        ("body.fan", lambda o: _numbers("body.fan", jb.fan(body, [0.0, 40.0, 78.5]), o)),
        ("body.stability", lambda o: _numbers("body.stability", jb.rotor_stability(body, 20.0, 80.0, n_grid=4), o)),
        ("body.sensitivity.onera", lambda o: _numbers("body.sensitivity.onera",
                                                      jb.sensitivity(body, "onera-exact", n_azimuth=16), o)),
        ("body.sensitivity.classical", lambda o: _numbers("body.sensitivity.classical",
                                                          jb.sensitivity(body, "classical-exact", n_azimuth=16), o)),
        ("rot.onera-exact", lambda o: _result_arrays("rot.onera-exact", jb.variance(rot, "onera-exact", **GRID), o)),
        ("rot.classical-exact", lambda o: _result_arrays("rot.classical-exact", jb.variance(
            rot, "classical-exact", pair_tol=1e-2, **GRID), o)),
        ("rot.classical-tf", lambda o: _result_arrays("rot.classical-tf", jb.variance(
            rot, "classical-tf", pair_tol=1e-1, tol=1e-4, **GRID), o)),
        ("rot.onera-mc", lambda o: _result_arrays("rot.onera-mc", jb.variance(
            rot, "onera-mc", **MC), o)),
        ("rot.onera-superposed", lambda o: _result_arrays("rot.onera-superposed", jb.variance(
            rot, "onera-superposed", groups=2, **MC), o)),
    ]
    # the order of the run: one job of each code path first, so that a run cut short covers them all
    first = ["paper.onera-exact", "paper.classical-exact", "paper.onera-mc", "body.classical-exact", "body.onera-exact",
             "rot.onera-exact", "rot.onera-mc", "rot.classical-exact", "paper.onera-superposed",
             "rot.onera-superposed", "body.onera-mc", "body.onera-superposed", "paper.classical-tf", "body.classical-tf",
             "paper.modes", "body.modes", "body.fan", "paper.sensitivity.onera", "body.sensitivity.classical"]
    jobs.sort(key=lambda j: first.index(j[0]) if j[0] in first else len(first))
    for name, fn in jobs:
        if only and not any(name.startswith(p) for p in only):
            continue
        _run(name, fn, out, timings)
        if path:  # after every job: a run cut short still leaves what it computed
            _save(path, out)
    print(f"{'total':48s} {sum(timings.values()):8.1f} s")
    return out


def compare(a_path, b_path, rtol, common=False) -> int:
    a, b = np.load(a_path, allow_pickle=False), np.load(b_path, allow_pickle=False)
    keys = sorted(set(a.files) | set(b.files))
    if common:  # only the quantities both runs computed (a run cut short)
        left = len(keys)
        keys = sorted(set(a.files) & set(b.files))
        print(f"--common: {len(keys)} quantities in both, {left - len(keys)} in one only (not compared)")
    bad = 0
    width = max(len(k) for k in keys)
    n_identical = 0
    for k in keys:
        if k not in a.files or k not in b.files:
            print(f"{k:{width}s}  only in {'A' if k in a.files else 'B'}")
            bad += 1
            continue
        x, y = a[k], b[k]
        if x.dtype.kind in "US" or y.dtype.kind in "US":
            same = x.dtype.kind == y.dtype.kind and np.array_equal(x, y)
            msg = "bit-identical" if same else f"text differs: {x!r} vs {y!r}"
            bad += not same
        elif x.shape != y.shape:
            msg, same = f"shape {x.shape} vs {y.shape}", False
            bad += 1
        elif x.tobytes() == y.tobytes():
            msg, same = "bit-identical", True
        else:
            xf, yf = x.astype(complex if np.iscomplexobj(x) or np.iscomplexobj(y) else float), y
            scale = np.max(np.abs(xf)) if xf.size else 0.0
            diff = np.max(np.abs(xf - yf)) if xf.size else 0.0
            rel = diff / scale if scale > 0 else (0.0 if diff == 0 else math.inf)
            same = rel <= rtol or (np.isnan(diff) and np.array_equal(x, y, equal_nan=True))
            msg = f"max rel diff {rel:.3e}" + ("" if same else f"  > {rtol:g}")
            bad += not same
        n_identical += msg == "bit-identical"
        print(f"{k:{width}s}  {msg}")
    print(f"{len(keys)} quantities: {n_identical} bit-identical, {len(keys) - n_identical - bad} within {rtol:g}, "
          f"{bad} differ or missing")
    return 1 if bad else 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", help="the .npz to write")
    p.add_argument("--only", nargs="*", help="run only the jobs whose names start with these")
    p.add_argument("--compare", nargs=2, metavar=("A", "B"), help="compare two .npz files")
    p.add_argument("--rtol", type=float, default=1e-12)
    p.add_argument("--common", action="store_true", help="compare only the quantities in both files")
    args = p.parse_args(argv)
    if args.compare:
        return compare(*args.compare, args.rtol, args.common)
    if not args.out:
        p.error("--out or --compare")
    out = compute(args.only, args.out)
    _save(args.out, out)
    print(f"{len(out)} arrays -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Faults and limits (issue 21): periodic step counts and the confirmed verdict,
gravity buckling, checkpoints and paths validated, resource estimates."""

from __future__ import annotations

import json
import math
import os
import signal
import zipfile

import jax
import numpy as np
import pytest

import jaxblade
import jaxblade.cli.main as cli_main
from jaxblade import api, limits
from jaxblade.compiled import jitted
from jaxblade.casefile import CaseFileError, load_case, to_case
from jaxblade.checks import output_path
from jaxblade.cli import checks as cli_checks
from jaxblade.cli import common
from jaxblade.cli.main import main
from jaxblade.errors import InputError, UnstableSystemError
from jaxblade.limits import check_resources, step_map_estimate
from jaxblade.mc import checkpoint as ckpt
from jaxblade.mc.sums import Accumulator
from jaxblade.periodic.exact import onera_multipliers
from jaxblade.periodic.floquet import check_stable, confirmed_stable
from jaxblade.periodic.stepcount import H_LAMBDA, fastest_rate, steps_per_period
from jaxblade.turbulence import TimeGrid, paper_alpha_g, spectra, synthesize_records

from .mc.test_checkpoint import ARGV, CHUNK, signal_at_first_checkpoint

#: the realizations of the Ctrl-C run: long after its first checkpoint (a chunk of CHUNK).
#: 20000 ran out in 4.7 s after the first checkpoint (measured, warm) and a loaded CI
#: machine's poller once missed that window (exit 0); 400000 leaves about 90 s, and a
#: run that takes the signal stops at once, so the test's time does not grow with it
LONG = 400000

# ---------------------------------------------------------------- step counts and verdicts


def test_default_step_count_unchanged_and_long_period_raised():
    # the paper's case keeps its 200 steps a period (its numbers bit for bit); at 1 Hz
    # the count follows h (omega_model + omega_bin) <= H_LAMBDA
    case = jaxblade.default_case()
    assert steps_per_period(case) == 200
    slow = jaxblade.default_case(omega=2 * math.pi * 1.0)
    n = steps_per_period(slow)
    assert n == math.ceil(1.0 * fastest_rate(slow) / H_LAMBDA) > 1000
    assert 1.0 / n * fastest_rate(slow) <= H_LAMBDA


def test_nonfinite_multipliers_carry_multiplier_and_rate():
    # an infinite multiplier (the monodromy overflows) is unstable; a NaN is not a number,
    # neither an overflow nor an instability (tests/integrate/test_integrate.py: the step maps)
    with pytest.raises(UnstableSystemError) as e:
        check_stable(np.array([np.inf, 0.5]), 0.125)
    assert e.value.multiplier is not None and math.isinf(abs(e.value.multiplier))
    assert e.value.growth_rate == math.inf and "growth rate" in str(e.value)
    with pytest.raises(InputError, match="NaN"):
        check_stable(np.array([np.nan, 0.5]), 0.125)


def test_unstable_verdict_confirmed_by_step_doubling():
    # a stable system whose coarse integration diverged: the verdict is refined, not given
    calls = []

    def remultiply(n):
        calls.append(n)
        return np.array([0.37, 0.1]) if n >= 400 else np.array([np.inf])

    rho, n = confirmed_stable(np.array([np.inf]), 1.0, "test", 200, remultiply)
    assert (rho, n) == (0.37, 800) and calls == [400, 800]
    # a truly unstable one: two counts agree, UnstableSystemError with the multiplier
    with pytest.raises(UnstableSystemError) as e:
        confirmed_stable(np.array([1.5]), 1.0, "test", 200, lambda n: np.array([1.2 + 1e-9 / n]))
    assert abs(e.value.multiplier - 1.2) < 1e-6 and e.value.growth_rate == pytest.approx(math.log(1.2))


@pytest.mark.slow
def test_long_period_is_stable_and_matches_the_discrete_maps():
    # issue 21: --omega-hz 1 was called unstable (non-finite multipliers); the MC's exact
    # per-step maps (a second method) give max |rho| = 0.37
    case = jaxblade.default_case(omega=2 * math.pi * 1.0, n_bins=4)
    r = jaxblade.variance(case, "onera-exact", n_azimuth=40)
    d = jaxblade.variance(case, "onera-exact", discrete_dt=1.0 / 800.0)
    assert np.all(np.isfinite(r.var_w)) and r.info["steps_per_cycle"] >= 1573
    rho_d = d.info["floquet_max_modulus"]  # 0.3706649 (the same to 1e-12 at dt = 1/1600)
    assert 0.3 < rho_d < 0.45
    # RK4 at the chosen count (h |lambda| <= 0.9 over a 1 s period): 0.36974, i.e. 2.5e-3
    # low; twice the steps 0.370638 (7e-5), four times 0.3706642 (2e-6): fourth order
    # towards the discrete maps' value
    assert r.info["floquet_max_modulus"] == pytest.approx(rho_d, rel=5e-3)
    rho_2 = float(np.max(np.abs(np.asarray(jitted(onera_multipliers, n_steps=2 * 1600)(case)))))
    assert rho_2 == pytest.approx(rho_d, rel=2e-4)
    assert np.max(r.var_w) == pytest.approx(np.max(d.var_w), rel=0.02)


def test_gravity_buckling_names_g():
    case = jaxblade.default_case()
    heavy = jaxblade.Case(blade=jaxblade.params.replace(case.blade, g=1e4), flow=case.flow)
    with pytest.raises(InputError) as e:
        jaxblade.modes(heavy)
    assert e.value.name == "Blade.g" and e.value.value == 1e4
    with pytest.raises(InputError) as e:
        steps_per_period(heavy)  # the exact methods' first step, before any compile of theirs
    assert e.value.name == "Blade.g"


# ---------------------------------------------------------------- constructors


@pytest.mark.parametrize("bad", [True, "23", [23.0], None, 1 + 2j, np.bool_(True)])
def test_flow_refuses_non_numbers(bad):
    with pytest.raises(InputError) as e:
        jaxblade.Flow(mu=bad)
    assert e.value.name == "Flow.mu"


def test_case_needs_a_blade():
    with pytest.raises(InputError) as e:
        jaxblade.Case(blade=None)
    assert e.value.name == "Case.blade"


# ---------------------------------------------------------------- checkpoints


def _write(path, **arrays):
    with open(path, "wb") as f:
        np.savez(f, **arrays)


def _good(shape=(8, 4), count=128):
    st = Accumulator.empty(shape).add({f: np.ones(shape) for f in ("m", "z", "mm", "zz", "zm")}, count).state()
    return dict(fingerprint=np.array("abc"), **st)


def test_checkpoint_reader_validates(tmp_path):
    p = str(tmp_path / "c.npz")
    _write(p, **_good())
    assert ckpt.load(p, "abc", realizations=512, lanes=128, shape=(8, 4)).count == 128
    bad = {
        "missing": {k: v for k, v in _good().items() if k != "sum_zz"},
        "shape": dict(_good(), sum_m=np.ones((3, 4))),
        "dtype": dict(_good(), sum_m=np.array(["x"] * 32).reshape(8, 4)),
        "nan": dict(_good(), sum_z=np.full((8, 4), np.nan)),
        "count": dict(_good(), count=np.array(1.5)),
    }
    for why, arrays in bad.items():
        _write(p, **arrays)
        with pytest.raises(InputError) as e:
            ckpt.load(p, "abc")
        assert e.value.name == "checkpoint" and e.value.value == p, why
        assert "sum_" not in str(e.value), why  # no internal names
    # an object array: refused without unpickling
    with open(p, "wb") as f:
        np.savez(f, **dict(_good(), sum_m=np.array([{"a": 1}] * 2, dtype=object)))
    with pytest.raises(InputError):
        ckpt.load(p, "abc")
    # flipped bytes
    _write(p, **_good())
    raw = bytearray(open(p, "rb").read())
    for i in range(60, len(raw) - 60, 97):
        raw[i] ^= 0xFF
    open(p, "wb").write(bytes(raw))
    with pytest.raises(InputError):
        ckpt.load(p, "abc")
    # a count that is not a whole number of lane batches (resumed, it would be wrong)
    _write(p, **_good(count=100))
    with pytest.raises(InputError, match="lane batches"):
        ckpt.load(p, "abc", realizations=512, lanes=128)
    assert ckpt.load(p, "abc", realizations=100, lanes=128).count == 100  # a finished run's
    with pytest.raises(InputError, match="shape"):
        _write(p, **_good())
        ckpt.load(p, "abc", shape=(9, 4))
    assert zipfile  # (the archive format is NumPy's zip)


# ---------------------------------------------------------------- paths and sizes


def test_output_paths(tmp_path):
    f = tmp_path / "f.txt"
    f.write_text("x")
    assert output_path(str(tmp_path / "new.csv"), name="--out") == str(tmp_path / "new.csv")
    assert output_path(str(tmp_path / "a" / "b"), name="--out", kind="dir")
    for path, kind, text in ((str(tmp_path), "file", "not a directory"), (str(f), "dir", "existing file"),
                             (str(tmp_path / "no" / "x.csv"), "file", "existing directory"),
                             ("/proc/self/x", "file", "/proc"), ("", "file", "non-empty")):
        with pytest.raises(InputError, match=text) as e:
            output_path(path, name="--out", kind=kind)
        assert e.value.name == "--out"


def test_resource_limits_name_the_option(monkeypatch):
    with pytest.raises(InputError, match="memory") as e:
        check_resources("--bins", 10**9, memory_bytes=1e18)
    assert e.value.name == "--bins"
    with pytest.raises(InputError, match="work budget"):
        check_resources("--duration", 1e7, work=1e20)
    monkeypatch.setenv("JAXBLADE_WORK_LIMIT", "off")
    check_resources("--duration", 1e7, work=1e20)
    with pytest.raises(InputError) as e:
        jaxblade.lift(model="onera", k_omega=1e-12, theta0=0.1)
    assert e.value.name == "k_omega"


def test_case_file_k_omega_is_used(tmp_path):
    p = tmp_path / "k.toml"
    p.write_text('[figure]\nnumber = 1\nkind = "variance"\n[flow]\nk_omega = 0.3\n[sweep]\nparameter = "k_omega"\n'
                 "values = [0.3, 0.5]\n")
    c = load_case(p)
    b = float(to_case(c).blade.b)
    assert float(to_case(c).flow.omega) == pytest.approx(0.3 * 23.0 / b)
    assert float(to_case(c, 0.5).flow.omega) == pytest.approx(0.5 * 23.0 / b)
    assert os.path.exists(p)


def test_sweep_of_millions_refused(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('[figure]\nnumber = 1\nkind = "variance"\n[sweep]\nparameter = "mu"\nvalues = ['
                 + ", ".join(["0.1"] * 5000) + "]\n")
    with pytest.raises(CaseFileError, match="at most 1000"):
        load_case(p)


def test_ctrl_c_at_start_up_and_nan_without_json(monkeypatch, capsys):
    def interrupted():
        raise KeyboardInterrupt

    monkeypatch.setattr(cli_main, "build_parser", interrupted)
    assert cli_main.main(["modes"]) == 130
    err = capsys.readouterr().err
    assert err.strip() == "jaxblade: interrupted" and "Traceback" not in err
    with pytest.raises(InputError):  # the finite-result check runs without --json too
        common.emit(type("A", (), {"json": False})(), {"x": float("nan")}, "x = nan")


@pytest.mark.slow
def test_flutter_on_a_coarse_grid_finds_the_first_crossing():
    # issue 21: 8 speeds on 0.5-1000 m/s reported a divergence at 512 m/s; the default
    # grid's (and a fine grid's) is 53.2296 m/s. The grid is refined until resolved.
    case = jaxblade.default_case()
    coarse = jaxblade.flutter(case, "onera", u_max=1000.0, n_grid=8)
    default = jaxblade.flutter(case, "onera")
    assert default.flutter_speed_m_s == pytest.approx(53.229584, abs=1e-5)
    assert coarse.flutter_speed_m_s == pytest.approx(default.flutter_speed_m_s, abs=1e-5)
    assert len(coarse.grid_u_m_s) > 8 and len(default.grid_u_m_s) == 200


# ---------------------------------------------------------------- sizes in the Python API (one estimate)


def _small_case(**kw):
    return jaxblade.default_case(n_flap=2, n_torsion=1, n_elements=2, n_bins=4, **kw)


def test_api_refuses_sizes_past_the_machine_before_running(monkeypatch):
    # onera-mc and onera-superposed: the Monte Carlo estimate the CLI makes, named by the
    # API's own option, before the solver is called (it would fail the test)
    def never(*a, **k):
        raise AssertionError("the solver ran")

    monkeypatch.setattr(api, "onera_mc_variance", never)
    monkeypatch.setattr(api, "superposed_variance", never)
    case = jaxblade.default_case()
    for method, opts, name in (("onera-mc", dict(realizations=10**7), "realizations"),
                               ("onera-mc", dict(duration=1e7), "duration"),
                               ("onera-mc", dict(dt=1e-7, duration=100.0), "dt"),
                               ("onera-superposed", dict(duration=1e7), "duration")):
        with pytest.raises(InputError) as e:
            jaxblade.variance(case, method, **opts)
        assert e.value.name == name and e.value.value == opts[name]
        assert ("memory" in e.value.allowed) or ("work budget" in e.value.allowed)
    # the same estimate as the command line's: the same words and numbers after the name
    with pytest.raises(InputError) as e:
        jaxblade.variance(case, "onera-mc", realizations=10**7)

    args = type("A", (), dict(command="variance", method="onera-mc", realizations=10**7, duration=15.0, dt=1 / 800,
                              n_flap=3, n_torsion=2, n_elements=4, single_record=False))()
    with pytest.raises(InputError) as c:
        cli_checks._mc_sizes(args)
    assert c.value.name == "--realizations" and c.value.allowed == e.value.allowed
    # the single record runs realization 0 only: its count is not blamed
    with pytest.raises(InputError) as e:
        jaxblade.variance(case, "onera-mc", single_record=True, realizations=10**7, duration=1e7)
    assert e.value.name == "duration"
    assert main(["variance", "--method", "onera-mc", "--realizations", "10000000"]) == 2


def test_gust_synthesis_api_refuses_sizes_past_the_machine(monkeypatch):
    key, bins = jax.random.PRNGKey(0), paper_alpha_g(0.0027)
    for r, grid, name in ((np.arange(10**6), TimeGrid(), "realizations"),
                          (np.arange(2), TimeGrid(n_t=10**10), "grid.n_t")):
        with pytest.raises(InputError, match="memory|work budget") as e:
            synthesize_records(key, r, grid, bins)
        assert e.value.name == name
    assert np.asarray(synthesize_records(key, np.arange(2), TimeGrid(n_t=64), bins)).shape == (2, 64)
    monkeypatch.setenv("JAXBLADE_WORK_LIMIT", "1e6")  # 2 records of 12,000 samples on 40 bins: ~4e6
    with pytest.raises(InputError) as e:
        synthesize_records(key, np.arange(2), TimeGrid(), bins)
    assert e.value.name == "realizations" and "work budget" in e.value.allowed


# ---------------------------------------------------------------- the periodic examples


@pytest.mark.slow
def test_periodic_refusals_name_what_sets_the_size(monkeypatch, capsys):
    # a gust band to 1 MHz, 20 + 20 modes, a period of 1000 s: the RK4 step count
    # follows the fastest rate (docs/model.md, "Step count"), and a size past the
    # machine is refused naming what sets it, with the estimate, never a false
    # "unstable". The machine is taken as 8 GiB here, so the verdict does not depend
    # on the one running the test.
    monkeypatch.setattr(limits, "machine_memory_bytes", lambda: 8 * 1024**3)
    small = ["--n-flap", "2", "--n-torsion", "1", "--n-elements", "2", "--bins", "4", "--azimuth-bins", "20"]
    for argv, name in ((["--method", "onera-exact", "--band-hz", "0", "1e6"], "--band-hz = 1000000.0"),
                       (["--method", "classical-exact", "--band-hz", "0", "1e6"], "--band-hz = 1000000.0"),
                       (["--method", "onera-exact", "--omega-hz", "0.001"], "--omega-hz = 0.001")):
        assert main(["variance", *argv, *small]) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and name in err[0] and "steps a period" in err[0] and "GB" in err[0], (argv, err)


@pytest.mark.slow
def test_twenty_plus_twenty_modes_refusal_names_the_modes(monkeypatch, capsys):
    # the highest of 20 flap modes sets the step count (9580 a period, not the
    # period's 200): the refusal names --n-flap, not Flow.omega or --n-elements
    monkeypatch.setattr(limits, "machine_memory_bytes", lambda: 8 * 1024**3)
    assert main(["variance", "--method", "onera-exact", "--n-flap", "20", "--n-torsion", "20", "--bins", "4",
                 "--azimuth-bins", "20"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--n-flap = 20" in err[0] and "85 states" in err[0], err


def test_stiff_discrete_maps_are_refused_with_their_time(capsys):
    """issue 32: `variance --method onera-exact --discrete --lambda 2e4 --mu 0.3 --n-flap 2
    --n-torsion 1 --bins 4` (100 steps of 65536 sequential substeps) ran past 900 s while its
    FLOP count (30 m^3 a substep) was within the budget: the estimate counts each substep's
    latency (limits.SUBSTEP_SECONDS), so it is refused by name, before any solver compiles,
    with its predicted seconds; 16x fewer substeps (lambda = 2e3, about 130 s) stay accepted."""
    argv = ["variance", "--method", "onera-exact", "--discrete", "--mu", "0.3", "--n-flap", "2", "--n-torsion", "1",
            "--bins", "4", "--lambda"]
    assert main(argv + ["2e4"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--lambda = 20000.0" in err[0] and "65536 sequential substeps" in err[0], err
    assert "about 2.1e+03 s at 300 us a substep" in err[0] and "work budget" in err[0], err
    assert "an estimated run time" in err[0] and "dispatch latency" in err[0], err
    m = 13  # 2 (2 + 1) + 4 elements + 3 (the augmented input)
    check_resources("lambda", 2e3, **step_map_estimate(100, 4096, m))


# ---------------------------------------------------------------- levels that overflow


def test_psd_table_and_sigma_that_overflow_are_named(tmp_path, capsys):
    t = tmp_path / "psd.txt"
    t.write_text("# f_hz G\n0 1e-3\n100 1e308\n")
    for argv in (["gust", "--spectrum", "table", "--table", str(t)],
                 ["variance", "--method", "onera-exact", "--spectrum", "table", "--table", str(t), "--bins", "4"]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--table" in err[0] and "line 3" in err[0] and "1e+100" in err[0], err
    for argv in (["gust", "--spectrum", "dryden", "--sigma", "1e200"],
                 ["variance", "--method", "classical-exact", "--spectrum", "dryden", "--sigma", "1e200",
                  "--length-scale", "10"]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--sigma = 1e+200" in err[0] and "1e+50" in err[0], err
    with pytest.raises(InputError) as e:
        spectra.table_psd([0.0, 100.0], [1.0, 1e308], f_lo_hz=0.0, f_hi_hz=40.0, n_bins=4)
    assert e.value.name == "psd_table"
    with pytest.raises(InputError) as e:
        spectra.dryden(1.0, 1e60, 10.0, 23.0)
    assert e.value.name == "sigma"
    # the limits themselves still pass
    assert float(spectra.table_psd([0.0, 100.0], [1.0, 1e100], f_lo_hz=0.0, f_hi_hz=40.0, n_bins=4).psd[-1]) > 0


# ---------------------------------------------------------------- onera-exact --discrete takes --azimuth-bins


@pytest.mark.slow
def test_discrete_exact_takes_the_azimuth_count(capsys):
    case = _small_case()
    every = jaxblade.variance(case, "onera-exact", discrete_dt=1 / 800)  # P = T/dt = 100 instants
    twenty = jaxblade.variance(case, "onera-exact", discrete_dt=1 / 800, n_azimuth=20)
    assert len(every.psi_over_pi) == 100 and len(twenty.psi_over_pi) == 20
    np.testing.assert_array_equal(np.asarray(twenty.psi_over_pi), 2 * np.arange(20) / 20)
    np.testing.assert_array_equal(np.asarray(twenty.var_w), np.asarray(every.var_w)[::5])  # the same instants
    np.testing.assert_array_equal(np.asarray(twenty.var_phi), np.asarray(every.var_phi)[::5])
    for opts, name in ((dict(n_azimuth=30), "n_azimuth"), (dict(integrator="magnus4"), "integrator"),
                       (dict(steps_per_azimuth=4), "steps_per_azimuth")):
        with pytest.raises(InputError) as e:
            jaxblade.variance(case, "onera-exact", discrete_dt=1 / 800, **opts)
        assert e.value.name == name
    argv = ["variance", "--method", "onera-exact", "--discrete", "--n-flap", "2", "--n-torsion", "1",
            "--n-elements", "2", "--bins", "4", "--json"]
    assert main(argv + ["--azimuth-bins", "20"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["method"] == "onera-exact-discrete" and len(d["psi_over_pi"]) == 20
    assert main(argv + ["--azimuth-bins", "30"]) == 2
    err = capsys.readouterr().err
    assert "--azimuth-bins = 30" in err and "divisor" in err
    # the default 100 where it is not a divisor (10 Hz: 80 steps a cycle): every step, said on stderr
    assert main(argv + ["--omega-hz", "10"]) == 0
    cap = capsys.readouterr()
    assert len(json.loads(cap.out)["psi_over_pi"]) == 80 and "reporting every step" in cap.err


# ---------------------------------------------------------------- Ctrl-C in a real process


@pytest.mark.slow
def test_sigint_mid_run_exits_130_and_leaves_a_whole_checkpoint(tmp_path):
    """A real `python -m jaxblade variance --method onera-mc --checkpoint F`, sent SIGINT
    (Ctrl-C) as soon as its first checkpoint is on disk: exit 130, one line on stderr, no
    traceback, and a whole checkpoint left (an interrupt writes none of its own: it is
    the one a chunk wrote, whose resume to the uninterrupted result
    tests/mc/test_checkpoint.py checks after a SIGKILL). A new process (a signal to this
    one would stop pytest), so its time is JAX's start and the kernel's compile."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ck = tmp_path / "run.ckpt.npz"
    # many chunks after the first: on a loaded machine the poller can lag the run by a
    # second or more, and a run of 120 warm chunks had finished before the signal came
    long = [*ARGV[:ARGV.index("--realizations") + 1], str(LONG), *ARGV[ARGV.index("--realizations") + 2:]]
    proc, out, err = signal_at_first_checkpoint(ck, signal.SIGINT, cwd=root, argv=long)
    assert proc.returncode == 130, (proc.returncode, out.decode()[-300:], err.decode()[-2000:])
    assert out == b"" and err.decode().strip().splitlines() == ["jaxblade: interrupted"], err.decode()[-2000:]
    with np.load(ck, allow_pickle=False) as st:
        done = int(st["count"])
    assert CHUNK <= done < LONG and done % CHUNK == 0, done

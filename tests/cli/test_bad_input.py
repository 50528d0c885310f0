"""Bad input through the real CLI (issue 10): every row must exit 2 with exactly one
line on stderr that names the parameter and the value, no traceback and nothing on
stdout, before anything is compiled.

Most rows call ``jaxblade.cli.main.main(argv)`` in-process (argparse's own errors
raise SystemExit(2); cli.main.OneLineParser prints them on one line); a handful go
through real subprocesses (``python -m jaxblade``) to check the process exit code and
the real stderr stream.
"""

import subprocess
import sys

import pytest

from jaxblade.cli.main import main

MC = ["variance", "--method", "onera-mc"]
V = ["variance"]

# (id, argv, what the one line must contain: the parameter, the value)
ROWS = [
    # flow
    ("u0-zero", V + ["--u0", "0"], "--u0", "0.0"),
    ("u0-negative", V + ["--u0", "-23"], "--u0", "-23.0"),
    ("u0-nan", V + ["--u0", "nan"], "--u0", "nan"),
    ("u0-inf", V + ["--u0", "inf"], "--u0", "inf"),
    ("u0-text", V + ["--u0", "fast"], "--u0", "'fast'"),
    ("mu-one", V + ["--mu", "1"], "--mu", "1.0"),
    ("mu-above-one", V + ["--mu", "1.5"], "--mu", "1.5"),
    ("mu-negative", V + ["--mu", "-0.1"], "--mu", "-0.1"),
    ("mu-nan", V + ["--mu", "nan"], "--mu", "nan"),
    ("omega-zero", V + ["--omega-hz", "0"], "--omega-hz", "0.0"),
    ("omega-inf", V + ["--omega-hz", "inf"], "--omega-hz", "inf"),
    ("omega-negative", V + ["--omega-hz", "-8"], "--omega-hz", "-8.0"),
    ("theta0-range", V + ["--theta0-deg", "60"], "--theta0-deg", "60.0"),
    ("theta0-nan", V + ["--theta0-deg", "nan"], "--theta0-deg", "nan"),
    ("lambda-zero", V + ["--lambda", "0"], "--lambda", "0.0"),
    ("lambda-negative", V + ["--lambda", "-0.15"], "--lambda", "-0.15"),
    # sizes
    ("n-flap-0", V + ["--n-flap", "0"], "--n-flap", "0"),
    ("n-flap-21", V + ["--n-flap", "21"], "--n-flap", "21"),
    ("n-flap-float", V + ["--n-flap", "2.5"], "--n-flap", "'2.5'"),
    ("n-torsion-0", V + ["--n-torsion", "0"], "--n-torsion", "0"),
    ("n-elements-0", V + ["--n-elements", "0"], "--n-elements", "0"),
    ("modes-n-flap-21", ["modes", "--n-flap", "21"], "n_flap", "21"),
    ("modes-n-torsion-0", ["modes", "--n-torsion", "0"], "n_torsion", "0"),
    # ensemble and time grid
    ("realizations-0", MC + ["--realizations", "0"], "--realizations", "0"),
    ("realizations-negative", MC + ["--realizations", "-5"], "--realizations", "-5"),
    ("chunk-0", MC + ["--chunk", "0"], "--chunk", "0"),
    ("seed-negative", V + ["--seed", "-1"], "--seed", "-1"),
    ("dt-zero", MC + ["--dt", "0"], "--dt", "0.0"),
    ("dt-negative", MC + ["--dt", "-0.001"], "--dt", "-0.001"),
    ("dt-nan", MC + ["--dt", "nan"], "--dt", "nan"),
    # 1/(2 x 40 Hz) = 12.5 ms
    ("dt-gust-nyquist", MC + ["--dt", "0.02"], "--dt", "0.02"),
    # u_eta's components reach 80 Hz: 6.25 ms
    ("dt-u-eta-nyquist", MC + ["--u-eta-rms-ratio", "0.02", "--dt", "0.008"], "--dt", "0.008"),
    # highest natural frequency 185.8 Hz with 3 + 2 modes: 2.69 ms
    ("dt-model-frequency", MC + ["--dt", "0.003"], "--dt", "0.003"),
    # 5 flap modes (about 580 Hz) at the default 1/800 s
    ("dt-model-5-flap", MC + ["--raw", "--n-flap", "5"], "--dt", "0.00125"),
    ("duration-zero", MC + ["--duration", "0"], "--duration", "0.0"),
    ("duration-negative", MC + ["--duration", "-15"], "--duration", "-15.0"),
    ("duration-below-cycle", MC + ["--duration", "0.1"], "--duration", "0.1"),
    ("azimuth-bins-2", V + ["--azimuth-bins", "2"], "--azimuth-bins", "2"),
    ("resume-no-checkpoint", MC + ["--resume"], "--resume", "True"),
    ("checkpoint-no-directory", MC + ["--checkpoint", "{tmp}/nodir/ck.npz"], "--checkpoint", "ck.npz"),
    ("checkpoint-is-directory", MC + ["--checkpoint", "{tmp}/adir.toml"], "--checkpoint", "adir.toml"),
    ("checkpoint-not-a-checkpoint", MC + ["--resume", "--checkpoint", "{tmp}/bad.txt"], "--checkpoint", "bad.txt"),
    # a valid archive whose fingerprint is another run's: the solver's own check (compiles the
    # periodic maps first, about 10 s)
    ("checkpoint-other-run", MC + ["--realizations", "4", "--duration", "5", "--resume", "--checkpoint",
                                   "{tmp}/other_run.npz"], "--resume", "other_run.npz"),
    ("single-record-wrong-method", V + ["--method", "classical-exact", "--single-record"], "--single-record", "True"),
    ("u-eta-exact", V + ["--method", "classical-exact", "--u-eta-rms-ratio", "0.02"], "--u-eta-rms-ratio", "0.02"),
    ("u-eta-ratio-range", V + ["--u-eta-rms-ratio", "0.9"], "--u-eta-rms-ratio", "0.9"),
    ("u-eta-superposed", V + ["--method", "onera-superposed", "--u-eta-rms-ratio", "0.02"], "--u-eta-rms-ratio",
     "0.02"),
    ("superposed-dt-nyquist", V + ["--method", "onera-superposed", "--dt", "0.02"], "--dt", "0.02"),
    ("chunk-wrong-method", V + ["--method", "classical-exact", "--chunk", "128"], "--chunk", "128"),
    ("discrete-wrong-method", MC + ["--discrete"], "--discrete", "True"),
    # gust band and PSD
    ("bins-0", V + ["--bins", "0"], "--bins", "0"),
    ("bins-negative", V + ["--bins", "-4"], "--bins", "-4"),
    ("bin-width-not-dividing", V + ["--bin-width-hz", "0.7"], "--bin-width-hz", "0.7"),
    ("bin-width-zero", V + ["--bin-width-hz", "0"], "--bin-width-hz", "0.0"),
    ("bins-and-width", V + ["--bins", "4", "--bin-width-hz", "10"], "--bin-width-hz", "10.0"),
    ("band-reversed", V + ["--band-hz", "40", "0"], "--band-hz", "(40.0, 0.0)"),
    ("band-empty", V + ["--band-hz", "10", "10"], "--band-hz", "(10.0, 10.0)"),
    ("band-negative", V + ["--band-hz", "-5", "40"], "--band-hz", "(-5.0, 40.0)"),
    ("band-inf", V + ["--band-hz", "0", "inf"], "--band-hz", "(0.0, inf)"),
    ("psd-negative", V + ["--psd-deg2-hz", "-0.0027"], "--psd-deg2-hz", "-0.0027"),
    ("psd-nan", V + ["--psd-deg2-hz", "nan"], "--psd-deg2-hz", "nan"),
    ("psd-inf", V + ["--psd-deg2-hz", "inf"], "--psd-deg2-hz", "inf"),
    ("method-unknown", V + ["--method", "magic"], "--method", "'magic'"),
    ("option-unknown", V + ["--speed", "23"], "--speed", "23"),
    ("command-unknown", ["fly"], "fly", "'fly'"),
    # gust command
    ("gust-spectrum-unknown", ["gust", "--spectrum", "pink"], "--spectrum", "'pink'"),
    ("gust-dt-nyquist", ["gust", "--dt", "0.02"], "--band-hz", "40"),
    ("gust-dt-zero", ["gust", "--dt", "0"], "--dt", "0.0"),
    ("gust-duration-zero", ["gust", "--duration", "0"], "--duration", "0.0"),
    ("gust-realizations-0", ["gust", "--realizations", "0"], "--realizations", "0"),
    ("gust-seed-negative", ["gust", "--seed", "-3"], "--seed", "-3"),
    ("gust-level-negative", ["gust", "--psd-deg2-hz", "-1"], "--psd-deg2-hz", "-1.0"),
    ("gust-level-nan", ["gust", "--level", "nan"], "--psd-deg2-hz", "nan"),
    ("gust-bins-0", ["gust", "--bins", "0"], "--bins", "0"),
    ("gust-band-reversed", ["gust", "--band-hz", "40", "0"], "--band-hz", "(40.0, 0.0)"),
    ("gust-table-missing-file", ["gust", "--spectrum", "table", "--table", "{tmp}/none.txt"], "--table", "none.txt"),
    ("gust-table-malformed", ["gust", "--spectrum", "table", "--table", "{tmp}/bad.txt"], "--table", "'x y'"),
    ("gust-table-three-columns", ["gust", "--spectrum", "table", "--table", "{tmp}/three.txt"], "--table", "'1 2 3'"),
    ("gust-table-negative-psd", ["gust", "--spectrum", "table", "--table", "{tmp}/neg.txt"], "psd", "-2"),
    ("gust-sigma-negative", ["gust", "--spectrum", "dryden", "--sigma", "-1"], "--sigma", "-1.0"),
    # lift and fit-onera
    ("lift-u0-zero", ["lift", "--u0", "0"], "u0", "0.0"),
    ("lift-mu-one", ["lift", "--mu", "1"], "mu", "1.0"),
    ("lift-theta0-zero", ["lift", "--theta0-deg", "0"], "--theta0-deg", "0.0"),
    ("lift-k-negative", ["lift", "--k-omega", "-0.1"], "--k-omega", "-0.1"),
    ("lift-n-steps", ["lift", "--n-steps", "2"], "--n-steps", "2"),
    ("lift-lambda-nan", ["lift", "--lambda", "nan"], "lam", "nan"),
    ("fit-unknown-name", ["fit-onera", "--fit", "lambda,chord"], "--fit", "lambda,chord"),
    ("fit-mu-nan", ["fit-onera", "--mu", "nan"], "mu", "nan"),
    ("fit-mu-one", ["fit-onera", "--mu", "0.1,1.0"], "mu", "1.0"),
    ("fit-max-iter-0", ["fit-onera", "--max-iter", "0"], "max_iter", "0"),
    ("fit-tau-max", ["fit-onera", "--target", "wagner", "--tau-max", "0"], "tau_max", "0.0"),
    # case files
    ("case-missing", ["run", "{tmp}/none.toml"], "path", "none.toml"),
    ("case-directory", ["run", "{tmp}/adir.toml"], "path", "adir.toml"),
    ("case-not-utf8", ["run", "{tmp}/binary.toml"], "syntax", "byte 0"),
    ("case-syntax", ["run", "{tmp}/syntax.toml"], "syntax", "line"),
    ("case-unknown-key", ["run", "{tmp}/unknown_key.toml"], "flow.speed", "23.0"),
    ("case-unknown-table", ["run", "{tmp}/unknown_table.toml"], "[wing]", "(table)"),
    ("case-wrong-type", ["run", "{tmp}/wrong_type.toml"], "flow.u0_m_s", "'fast'"),
    ("case-out-of-range", ["run", "{tmp}/out_of_range.toml"], "flow.mu", "1.5"),
    ("case-inf", ["run", "{tmp}/inf.toml"], "flow.u0_m_s", "inf"),
    ("case-negative-realizations", ["run", "{tmp}/realizations.toml"], "run.realizations", "-4"),
    ("case-no-kind", ["run", "{tmp}/no_kind.toml"], "figure.kind", "is required"),
    ("case-no-number", ["run", "{tmp}/no_number.toml"], "figure.number", "is required"),
    ("case-no-figure", ["run", "{tmp}/no_figure.toml"], "no [figure] table", "jaxblade variance --case"),
    ("case-no-span", ["modes", "--case", "{tmp}/no_span.toml"], "blade.span_m", "is required"),
    ("paper-only-nothing", ["paper", "--only", "fig99", "--out", "{tmp}/paper"], "--only", "fig99"),
]

FILES = {
    "bad.txt": "f_hz G\n1 2\nx y\n",
    "three.txt": "1 2 3\n",
    "neg.txt": "0 1\n20 -2\n40 1\n",
    "syntax.toml": '[figure\nkind = "variance"\n',
    "unknown_key.toml": '[figure]\nkind = "variance"\n[flow]\nspeed = 23.0\n',
    "unknown_table.toml": '[figure]\nkind = "variance"\n[wing]\nspan = 1\n',
    "wrong_type.toml": '[figure]\nkind = "variance"\n[flow]\nu0_m_s = "fast"\n',
    "out_of_range.toml": '[figure]\nkind = "variance"\n[flow]\nmu = 1.5\n',
    "inf.toml": '[figure]\nkind = "variance"\n[flow]\nu0_m_s = inf\n',
    "realizations.toml": '[figure]\nkind = "variance"\n[run]\nrealizations = -4\n',
    "no_kind.toml": "[figure]\nnumber = 3\n",
    "no_number.toml": '[figure]\nkind = "variance"\n',
    "no_figure.toml": "[flow]\nmu = 0.2\n",
    "no_span.toml": "[blade]\nsemichord_m = 0.25\nEI_N_m2 = 2.0e4\nGJ_N_m2 = 1.0e4\nmass_kg_m = 5.0\n"
                    "inertia_kg_m = 0.05\ncg_ahead_of_ea_m = 0.0\nea_aft_of_midchord = 0.0\n",
}


@pytest.fixture(scope="module")
def tmp(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad_input")
    for name, text in FILES.items():
        (d / name).write_text(text)
    (d / "binary.toml").write_bytes(b"\xff\xfe\x00not toml")
    (d / "adir.toml").mkdir()
    import numpy as np

    np.savez(d / "other_run.npz", fingerprint=np.array("a different run"), count=np.array(0))
    return d


def _argv(argv, tmp):
    return [a.replace("{tmp}", str(tmp)) for a in argv]


def _check_one_line(rc, out, err, name, value):
    assert rc == 2, (rc, err)
    assert out == "", out
    assert "Traceback" not in err
    line = err.strip("\n")
    assert line and "\n" not in line, repr(err)
    assert name in line, line
    assert value in line, line


def test_table_has_at_least_40_rows():
    assert len(ROWS) >= 40
    assert len({r[0] for r in ROWS}) == len(ROWS)


@pytest.mark.slow
@pytest.mark.parametrize("row", ROWS, ids=[r[0] for r in ROWS])
def test_bad_input_in_process(row, tmp, capsys):
    _, argv, name, value = row
    try:
        rc = main(_argv(argv, tmp))
    except SystemExit as exc:  # argparse's errors
        rc = exc.code
    cap = capsys.readouterr()
    _check_one_line(rc, cap.out, cap.err, name, value)


# A handful through real processes: the exit status and the real stderr stream.
SUBPROCESS_ROWS = ["u0-nan", "u0-text", "dt-gust-nyquist", "case-wrong-type", "gust-table-malformed"]


@pytest.mark.slow
@pytest.mark.parametrize("row_id", SUBPROCESS_ROWS)
def test_bad_input_subprocess(row_id, tmp):
    _, argv, name, value = next(r for r in ROWS if r[0] == row_id)
    r = subprocess.run([sys.executable, "-m", "jaxblade", *_argv(argv, tmp)], capture_output=True, text=True,
                       timeout=300)
    _check_one_line(r.returncode, r.stdout, r.stderr, name, value)


def test_no_command_is_one_line():
    r = subprocess.run([sys.executable, "-m", "jaxblade"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "COMMAND" in r.stderr and r.stderr.strip("\n").count("\n") == 0

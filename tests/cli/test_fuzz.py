"""The fuzz corpus (tests/fuzz_corpus.py) against the contract of the CLI and the case
reader: exit 0 with finite results, 2 with exactly one named line on stderr, or 3 with
the Floquet multiplier and growth rate -- never a traceback. Most entries run
in-process through ``jaxblade.cli.main.main(argv)``; a handful as real subprocesses
(with a hang guard)."""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import subprocess
import sys
from collections import Counter

import pytest

from jaxblade.cli.main import main
from jaxblade.errors import InputError

from .. import fuzz_corpus as corpus

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as e:  # argparse (usage errors, --version)
            rc = e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
    return rc, out.getvalue(), err.getvalue()


def _lines(text):
    return [ln for ln in text.splitlines() if ln.strip() and ln.startswith("jaxblade")]


def _finite(x):
    if isinstance(x, dict):
        return all(_finite(v) for v in x.values())
    if isinstance(x, list):
        return all(_finite(v) for v in x)
    return not isinstance(x, float) or math.isfinite(x)


def check_contract(argv, rc, out, err):
    assert "Traceback" not in err + out, (argv, err[-2000:])
    if rc == 0:
        if "--json" in argv:
            assert _finite(json.loads(out)), argv
        assert "nan" not in out.lower().split(), argv
        return "0"
    lines = _lines(err)
    assert len(lines) == 1, (argv, err)
    if rc == 2:
        assert "error" in lines[0], (argv, lines)
        return "2"
    assert rc == 3, (argv, rc, err)
    assert "multiplier" in lines[0] and "growth rate" in lines[0], (argv, lines)
    return "3"


@pytest.mark.slow
def test_fuzz_cli_in_process(tmp_path, monkeypatch):
    """Over 60 s on 2 cores: every case of the fuzz corpus (every family, the option
    table's generated cases among them) is one command run; they share this process's
    compiled programs, which is why they run here and not one subprocess each."""
    monkeypatch.chdir(tmp_path)
    for name, text in corpus.FILES.items():
        (tmp_path / name).write_text(text)
    for name in corpus.FIFOS:
        os.mkfifo(tmp_path / name)
    counts = Counter()
    expected = [(a, "0") for a in corpus.OK] + [(a, "3") for a in corpus.UNSTABLE] + [(a, "2") for a in corpus.BAD]
    for argv, want in expected:
        got = check_contract(argv, *_run(list(argv)))
        assert got == want, (argv, got)
        counts[got] += 1
    assert sum(counts.values()) >= 100
    print("fuzz CLI outcomes:", dict(counts))


@pytest.mark.slow
def test_fuzz_case_reader(tmp_path):
    from jaxblade.casefile import MissingKeyError, NoFigureError, load_case, to_case

    counts = Counter()
    for i, text in enumerate(corpus.CASES):
        p = tmp_path / f"c{i}.toml"
        p.write_text(text, encoding="utf-8", errors="surrogateescape")
        try:
            c = load_case(p)
            to_case(c)
            if c.get("sweep"):
                for v in c["sweep"]["values"]:
                    to_case(c, v)
            counts["ok"] += 1
        except InputError as e:
            msg = str(e)
            # one line naming the file, and what is allowed or what is missing
            assert "\n" not in msg and str(p) in msg, msg
            assert "expected" in msg or isinstance(e, (MissingKeyError, NoFigureError)), msg
            counts["refused"] += 1
    assert counts["ok"] >= 5 and counts["refused"] >= 30
    print("fuzz case-reader outcomes:", dict(counts))


@pytest.mark.slow
@pytest.mark.parametrize("argv,want", corpus.SUBPROCESS)
def test_fuzz_subprocess(argv, want, tmp_path):
    env = dict(os.environ, PYTHONPATH=ROOT)
    # a hang guard, not a timing: the contract is "never past a time limit"
    r = subprocess.run([sys.executable, "-m", "jaxblade", *argv], capture_output=True, text=True, cwd=ROOT,
                       env=env, timeout=300)
    assert r.returncode == want, r.stderr
    assert "Traceback" not in r.stderr
    if want == 2:
        assert len(_lines(r.stderr)) == 1, r.stderr


# ------------------------------------------------ issue 32: the option table drives the cases

def _parsers():
    import argparse

    from jaxblade.cli.main import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return parser, sub.choices


def test_every_option_has_a_rule():
    """Each option of each subcommand is in exactly one of ALWAYS and RULES, so a new
    option without a rule fails here."""
    from jaxblade.cli.options import ALWAYS, RULES

    _, subs = _parsers()
    assert set(subs) == set(ALWAYS)
    for cmd, p in subs.items():
        dests = {a.dest for a in p._actions if a.dest != "help"}
        ruled = set(RULES.get(cmd, {}))
        assert not (ruled & ALWAYS[cmd]), (cmd, ruled & ALWAYS[cmd])
        assert dests == ruled | ALWAYS[cmd], (cmd, dests ^ (ruled | ALWAYS[cmd]))


def _typed(action):
    """argv words that type ``action``'s option with a plausible value."""
    opt = max(action.option_strings, key=len)
    if action.nargs == 0:
        return [opt]
    if action.choices:
        return [opt, list(action.choices)[-1]]
    if action.type is int:
        return [opt, "2"]
    if action.type is float:
        return [opt, "0.5"]
    return [opt, "x.csv"]


def _generated():
    from jaxblade.cli.options import RULES

    _, subs = _parsers()
    for cmd, rules in RULES.items():
        acts = {a.dest: a for a in subs[cmd]._actions}
        for dest, rule in rules.items():
            if rule.example is not None:
                yield [cmd, *rule.example], _typed(acts[dest])


def test_option_rules_refuse_generated(tmp_path, monkeypatch):
    """One command per rule of the table: the option typed where it does not apply is
    refused (exit 2, one line naming the option) before any work; the same command
    without it is not refused by the table (a default is never taken as typed)."""
    from jaxblade.cli.main import build_parser, given_options
    from jaxblade.cli.options import check_given

    monkeypatch.chdir(tmp_path)
    n = 0
    for base, typed in _generated():
        argv = base + typed
        rc, out, err = _run(argv)
        assert check_contract(argv, rc, out, err) == "2", argv
        assert f"{typed[0]} =" in _lines(err)[0] and "only with" in _lines(err)[0], (argv, err)
        parser = build_parser()
        args = parser.parse_args(base)
        check_given(args, given_options(parser, base))  # untyped: the default is not refused
        n += 1
    assert n >= 25
    print("generated option cases:", n)


def test_every_output_option_is_checked():
    """Every option that names a file written is in cli/checks.OUTPUTS (the one
    output-path check before any work)."""
    from jaxblade.cli.checks import OUTPUTS

    _, subs = _parsers()
    for cmd, p in subs.items():
        writes = {a.dest for a in p._actions if a.dest in ("out", "csv", "plot", "checkpoint", "png")
                  or a.dest.startswith("plot_") or a.dest.endswith("_csv")}
        assert writes == {attr for attr, *_ in OUTPUTS.get(cmd, [])}, cmd


def test_output_paths_refuse_special_files_generated(tmp_path, monkeypatch):
    """Every file output of OUTPUTS onto a character device, a FIFO, a link to a FIFO,
    a link to a regular file and a directory: exit 2 naming the option, nothing
    replaced, before any work."""
    from jaxblade.cli.checks import OUTPUTS

    monkeypatch.chdir(tmp_path)
    os.mkfifo("fifo")
    os.symlink("fifo", "link")
    with open("regular", "w") as f:
        f.write("kept")
    os.symlink("regular", "reglink")
    os.mkdir("d")
    need = {o: ["--method", "onera-mc"] for o in ("--checkpoint", "--distribution-csv", "--plot-distribution",
                                                  "--plot-crossings")}
    n = 0
    for cmd, outs in OUTPUTS.items():
        for _attr, opt, kind, _suffixes in outs:
            if kind != "file":
                continue
            for target in ("/dev/null", "fifo", "link", "reglink", "d"):
                argv = [cmd, *need.get(opt, []), opt, target]
                rc, out, err = _run(argv)
                assert check_contract(argv, rc, out, err) == "2", argv
                assert f"{opt} = " in _lines(err)[0], (argv, err)
                n += 1
    assert os.path.islink("link") and os.path.exists("/dev/null") and not os.path.isfile("/dev/null")
    assert os.path.islink("reglink") and open("regular").read() == "kept"
    assert n >= 25


def test_case_rules_refuse_with_a_rotor(tmp_path, monkeypatch):
    """The rules that need the built Case (cli/options.py, case=True): each option typed
    with a rotor case, where it changes nothing, is refused naming the option (and a
    rotor's own option, --advance-ratio, with a case without a rotor)."""
    from jaxblade.casefile import load_case, to_case
    from jaxblade.cli.options import RULES

    monkeypatch.chdir(tmp_path)
    rotor = os.path.join(ROOT, "examples", "rotor_blade.toml")
    plain = os.path.join(ROOT, "examples", "tapered_blade.toml")
    rotor_case = to_case(load_case(rotor, figure=False))
    _, subs = _parsers()
    n = 0
    for cmd, rules in RULES.items():
        acts = {a.dest: a for a in subs[cmd]._actions}
        for dest, rule in rules.items():
            if rule.case:
                typed = _typed(acts[dest])
                typed[-1] = "30" if typed[-1] == "0.5" and dest not in ("mu", "advance_ratio") else typed[-1]
                file = plain if rule.applies(None, rotor_case) else rotor  # where the option changes nothing
                argv = [cmd, "--case", file, *typed]
                rc, out, err = _run(argv)
                assert check_contract(argv, rc, out, err) == "2", argv
                assert f"{typed[0]} =" in _lines(err)[0] and "[rotor]" in _lines(err)[0], (argv, err)
                n += 1
    assert n >= 10  # u0, mu, omega_hz, theta0_deg of variance and sensitivity; flutter's --u-max/--u-min


def test_run_only_tables_noted_with_case(tmp_path):
    """A --case file's [sweep] / [quick] tables, which only `jaxblade run` reads, are
    named on stderr by the other commands (the result is that of the file without them)."""
    p = tmp_path / "c.toml"
    p.write_text('[sweep]\nparameter = "mu"\nvalues = [0.1, 0.2]\n[quick]\nbins = 4\n')
    rc, out, err = _run(["modes", "--case", str(p)])
    assert rc == 0
    note = [ln for ln in err.splitlines() if "note" in ln]
    assert len(note) == 1 and "[sweep], [quick]" in note[0] and "jaxblade run" in note[0], err
    p.write_text('[flow]\nmu = 0.2\n')
    assert "note" not in _run(["modes", "--case", str(p)])[2]


def test_api_names_in_errors_are_the_flags_of_every_command(monkeypatch):
    """The API's names in a refusal (n_bins, n_azimuth, Flow.omega, from the solvers'
    resource estimates) read as the flags the user typed, for every command that has
    the flag (cli/options.py API_FLAGS, applied once in cli/main.py): sensitivity's and
    variance's refusals of a run too large name --bins, not n_bins."""
    from jaxblade.cli.options import API_FLAGS, as_cli_error

    _, subs = _parsers()
    flags = {o for p in subs.values() for a in p._actions for o in a.option_strings}
    assert set(API_FLAGS.values()) <= flags, set(API_FLAGS.values()) - flags  # no entry names a missing flag
    # the value in the flag's unit; a command without the flag keeps the API's name
    e = as_cli_error(InputError("Flow.omega", 2.0 * math.pi * 8.0, "x"), subs["variance"])
    assert (e.name, e.value) == ("--omega-hz", 8.0)
    assert as_cli_error(InputError("n_bins", 9, "x"), subs["modes"]).name == "n_bins"
    monkeypatch.setenv("JAXBLADE_WORK_LIMIT", "1e6")  # every run refused by its estimate, before any work
    for argv in (["sensitivity", "--bins", "2000"], ["variance", "--bins", "2000"],
                 ["sensitivity", "--azimuth-bins", "100000"]):
        rc, out, err = _run(argv)
        assert rc == 2 and len(_lines(err)) == 1, (argv, err)
        assert "n_bins" not in err and "n_azimuth" not in err and f"{argv[-2]} = " in err, (argv, err)


@pytest.mark.slow
def test_rotor_case_keys_that_do_nothing_are_noted(tmp_path):
    """A --case file's keys that its [rotor] makes do nothing are named on stderr: the
    [flow] keys the rotor's stream replaces by every command, the body-fixed field's
    [rotor] keys by a gust response (variance, sensitivity) but not by `gust` (which
    samples that field); a file without them (examples/rotor_blade.toml) has no note."""
    import argparse

    from jaxblade.cli.common import note_rotor_unused

    p = tmp_path / "r.toml"
    blade = open(os.path.join(ROOT, "examples", "rotor_blade.toml")).read().split("[rotor]")[0]
    p.write_text(blade + '[rotor]\nrpm = 750.0\nsigma_m_s = 0.5\n[flow]\nu0_m_s = 20.0\nmu = 0.2\nrho_kg_m3 = 1.2\n')
    rc, out, err = _run(["modes", "--case", str(p)])
    note = [ln for ln in err.splitlines() if "note" in ln]
    assert rc == 0 and len(note) == 1 and "flow.u0_m_s not used" in note[0] and "flow.mu not used" in note[0]
    assert "rho" not in note[0] and "sigma_m_s" not in note[0]
    for command, noted in (("variance", True), ("sensitivity", True), ("gust", False)):
        buf = io.StringIO()
        with contextlib.redirect_stderr(buf):
            note_rotor_unused(argparse.Namespace(case=str(p), command=command))
        assert ("rotor.sigma_m_s not used" in buf.getvalue()) == noted, (command, buf.getvalue())
    rc, out, err = _run(["modes", "--case", os.path.join(ROOT, "examples", "rotor_blade.toml")])
    assert rc == 0 and "note" not in err, err

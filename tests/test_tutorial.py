"""docs/tutorial.md (issue 30): every command in it runs, with the exit status its output
implies, and prints what the page shows (numbers to the digits shown, relative 1e-3);
the case file on the page is examples/my_wing.toml. In one process, so that the
commands share their compiled programs."""

import contextlib
import io
import math
import os
import re
import shlex

import pytest

from jaxblade.cli.main import main

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOC = os.path.join(ROOT, "docs", "tutorial.md")
NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def _blocks(lang):
    text = open(DOC).read()
    return re.findall(rf"```{lang}\n(.*?)```", text, flags=re.S)


def _sessions():
    """(argv, expected output lines) of every ``$ jaxblade ...`` line of the console blocks."""
    out = []
    for block in _blocks("console"):
        for chunk in re.split(r"^\$ ", block, flags=re.M)[1:]:
            line, *expected = chunk.rstrip("\n").split("\n")
            argv = shlex.split(line)
            assert argv[0] == "jaxblade", line
            out.append((argv[1:], expected))
    return out


def _same(shown: str, printed: str) -> bool:
    a, b = shown.split(), printed.split()
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        xs, ys = x.strip(",;()"), y.strip(",;()")
        if NUMBER.match(xs) and NUMBER.match(ys):
            if not math.isclose(float(xs), float(ys), rel_tol=1e-3, abs_tol=0.0):
                return False
        elif x != y:
            return False
    return True


def test_the_case_file_on_the_page_is_the_example():
    (shown,) = _blocks("toml")
    with open(os.path.join(ROOT, "examples", "my_wing.toml")) as f:
        assert shown == f.read()


def test_the_page_has_its_commands():
    names = [" ".join(argv[:1]) for argv, _ in _sessions()]
    assert names.count("variance") >= 5 and "modes" in names


@pytest.mark.slow
def test_every_command_prints_what_the_page_shows(monkeypatch):
    """Slow: seven commands, three compiled models (ONERA exact, classical exact, the
    ONERA Floquet check) at the page's small sizes: about 2 min on 2 shared cores."""
    monkeypatch.chdir(ROOT)
    for argv, expected in _sessions():
        o, e = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(o), contextlib.redirect_stderr(e):
            try:
                rc = main(argv)
            except SystemExit as exc:  # argparse
                rc = exc.code
        printed = (o.getvalue() + e.getvalue()).rstrip("\n").split("\n")
        want = 3 if expected[0].startswith("jaxblade: unstable:") else 2 if expected[0].startswith("jaxblade: error:") else 0
        assert rc == want, (argv, rc, printed)
        assert len(printed) == len(expected), (argv, printed)
        for shown, got in zip(expected, printed):
            assert _same(shown, got), (argv, shown, got)

"""Every example file runs with every command its comment lists, on defaults (issue 29,
item 8): the commands are read from the files' own "#   jaxblade ..." lines, so that a
file and its comment cannot drift apart. The cheapest (``modes``) runs for every file;
the rest are slow (each a flutter search or a variance of a full case: tens of seconds
to minutes)."""

import glob
import os
import shlex

import pytest

from jaxblade.cli.main import main

EXAMPLES = sorted(glob.glob(os.path.join("examples", "*.toml")))


def _listed(path):
    """The commands (argv lists) the example's comment lists."""
    out = []
    for line in open(path):
        s = line.lstrip("#").strip()
        if line.startswith("#") and s.startswith("jaxblade "):
            out.append(shlex.split(s, comments=True)[1:])
    return out


COMMANDS = [(p, argv) for p in EXAMPLES for argv in _listed(p)]


def test_every_example_lists_its_commands_and_they_name_the_file():
    assert len(EXAMPLES) >= 7
    for p in EXAMPLES:
        cmds = _listed(p)
        assert cmds, p
        for argv in cmds:
            assert argv[argv.index("--case") + 1] == p, (p, argv)


@pytest.mark.slow
@pytest.mark.parametrize("path", EXAMPLES)
def test_every_example_runs_modes(path, capsys, tmp_path):
    assert main(["modes", "--case", path]) == 0
    assert "flap 1" in capsys.readouterr().out


def _slow_ones():
    return [pytest.param(p, argv, id=f"{os.path.basename(p)}:{argv[0]}:{i}")
            for i, (p, argv) in enumerate(COMMANDS) if argv[0] != "modes"]


@pytest.mark.slow
@pytest.mark.parametrize("path, argv", _slow_ones())
def test_every_example_runs_its_listed_commands(path, argv, capsys, tmp_path, monkeypatch):
    """Each listed command exits 0 (an output file goes to a temporary directory).
    Slow: flutter searches and variances of the full cases (each 20 s to minutes)."""
    monkeypatch.chdir(tmp_path)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    argv = [os.path.join(root, a) if a == path else a for a in argv]
    rc = main(argv)
    cap = capsys.readouterr()
    assert rc == 0, (argv, cap.err[-2000:])

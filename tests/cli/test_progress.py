"""Progress on stderr (jaxblade/cli/progress.py, issue 30): the long commands hand a
``progress(done, total)`` callback to the core (the Monte Carlo's way); a bar is drawn
only on a terminal, and never with --no-progress."""

import io

import pytest

import jaxblade
from jaxblade.cli import progress as prog
from jaxblade.cli.main import main
from jaxblade.errors import InputError


class _Tty(io.StringIO):
    def isatty(self):
        return True


@pytest.mark.slow
def test_fan_calls_progress_once_per_speed():
    calls = []
    case = jaxblade.default_case(n_flap=1, n_torsion=1)
    fan = jaxblade.fan(case, [0.0, 5.0, 10.0], progress=lambda d, t: calls.append((d, t)))
    assert calls == [(1, 3), (2, 3), (3, 3)]
    assert fan.frequencies_hz.shape[0] == 3


def test_a_progress_that_is_not_a_function_is_refused_before_any_work():
    with pytest.raises(InputError, match="progress"):
        jaxblade.fan(jaxblade.default_case(n_flap=1, n_torsion=1), [0.0], progress="yes")


@pytest.mark.parametrize("tty, flag, drawn", [(True, [], True), (True, ["--no-progress"], False), (False, [], False)])
def test_the_bar_only_on_a_terminal_and_never_with_no_progress(monkeypatch, capsys, tty, flag, drawn):
    err = _Tty() if tty else io.StringIO()
    monkeypatch.setattr(prog.sys, "stderr", err)
    rc = main(["fan", "--speeds", "0", "10", "--n-flap", "1", "--n-torsion", "1", *flag])
    assert rc == 0
    assert ("fan [" in err.getvalue()) is drawn
    if drawn:  # the bar reached its end and its line was closed
        assert "2/2" in err.getvalue() and err.getvalue().endswith("\n")
    assert "fan [" not in capsys.readouterr().out

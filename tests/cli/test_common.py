"""The options shared by the subcommands (jaxblade.cli.common): ``--case`` reads the case
file's [run] table under the options typed on the command line, and says or refuses
the keys a subcommand does not use."""

from __future__ import annotations

import pytest

from jaxblade.casefile import CaseFileError

from ..test_general_blade import _write


RUN = """[blade]
n_flap = 1
n_torsion = 1
[gust]
bins = 2
[run]
methods = ["{m}"]
realizations = 16
dt_s = 0.002
azimuth_bins = 12
"""


def _parsed(argv):
    from jaxblade.cli.main import subparser, build_parser, given_options
    parser = build_parser()
    args = parser.parse_args(argv)
    args._given = given_options(parser, argv)
    return args, subparser(parser, argv[0])


def test_run_table_sets_the_untyped_options(tmp_path):
    from jaxblade.cli.common import apply_run_table
    f = str(_write(tmp_path, RUN.format(m="onera-mc-single")))
    args, sub = _parsed(["variance", "--case", f, "--azimuth-bins", "8"])
    assert apply_run_table(args, sub) == []
    assert args.method == "onera-mc" and args.single_record  # the file's
    assert args.realizations == 16 and args.dt == 0.002  # the file's
    assert args.azimuth_bins == 8  # typed: over the file
    assert args.seed == 0 and args.duration == 15.0  # neither: the option's default
    args, sub = _parsed(["variance", "--case", f, "--method", "classical-exact"])
    apply_run_table(args, sub)
    assert args.method == "classical-exact" and not args.single_record


def test_run_table_keys_unused_or_refused(tmp_path):
    from jaxblade.cli.common import apply_run_table
    f = str(_write(tmp_path, RUN.format(m="classical-exact")))
    args, sub = _parsed(["modes", "--case", f])
    assert apply_run_table(args, sub) == ["methods", "realizations", "dt_s", "azimuth_bins"]
    args, sub = _parsed(["sensitivity", "--case", f])
    assert apply_run_table(args, sub) == ["realizations", "dt_s"]
    assert args.method == "classical-exact" and args.azimuth_bins == 12
    g = str(_write(tmp_path, RUN.format(m="onera-mc"), "g.toml"))
    with pytest.raises(CaseFileError, match="run.methods"):  # not one of sensitivity's
        apply_run_table(*_parsed(["sensitivity", "--case", g]))
    h = str(_write(tmp_path, RUN.replace('["{m}"]', '["classical-exact", "onera-exact"]'), "h.toml"))
    with pytest.raises(CaseFileError, match="run.methods"):  # variance runs one
        apply_run_table(*_parsed(["variance", "--case", h]))
    args, sub = _parsed(["variance", "--case", h, "--method", "onera-exact"])
    apply_run_table(args, sub)
    assert args.method == "onera-exact"


@pytest.mark.slow
def test_cli_case_run_table_said_or_refused(tmp_path, capsys):
    from jaxblade.cli.main import main
    f = str(_write(tmp_path, RUN.format(m="classical-exact")))
    assert main(["modes", "--case", f]) == 0
    assert "[run] methods, realizations, dt_s, azimuth_bins not used by `jaxblade modes`" in capsys.readouterr().err
    bad = str(_write(tmp_path, RUN.replace('["{m}"]', '["classical-exact", "onera-exact"]'), "h.toml"))
    assert main(["variance", "--case", bad]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "run.methods" in err and "h.toml" in err


@pytest.mark.slow
def test_cli_variance_runs_the_case_files_run_table(tmp_path, capsys):
    import json

    from jaxblade.cli.main import main
    f = str(_write(tmp_path, RUN.format(m="classical-exact")))
    assert main(["variance", "--case", f, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["options"]["method"] == "classical-exact" and len(d["psi_over_pi"]) == 12

import json
import subprocess
import sys

import pytest

from jaxblade.cli.main import main


def _run(*args):
    return subprocess.run([sys.executable, "-m", "jaxblade", *args], capture_output=True, text=True, timeout=300)


def _json(capsys, *args):
    """The command's JSON, run in this process (these tests are about what it prints; the
    process's own exit and stderr: test_bad_mode_count_is_one_line_exit_2)."""
    capsys.readouterr()
    assert main([*args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_modes_json_calibrated(capsys):
    d = _json(capsys, "modes")
    assert d["frequencies_hz"][:2] == pytest.approx([10.0, 17.8], rel=1e-9)
    assert d["mode_labels"][:2] == ["flap 1", "torsion 1"]
    assert d["frequencies_hz"] == sorted(d["frequencies_hz"])
    assert len(d["mode_labels"]) == 5
    assert d["EI_N_m2"] > 0 and d["K_phi_N_m_per_rad"] > 0


def test_modes_raw_reports_table1_values(capsys):
    d = _json(capsys, "modes", "--raw")
    assert d["K_phi_N_m_per_rad"] == pytest.approx(2.1038, rel=1e-4)
    assert d["EI_N_m2"] == pytest.approx(6.461, rel=1e-3)


@pytest.mark.slow
def test_bad_mode_count_is_one_line_exit_2():
    r = _run("modes", "--n-flap", "0")
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0
    assert "n_flap" in r.stderr and "Traceback" not in r.stderr


def test_version_prints_the_package_version(capsys):
    import jaxblade
    from jaxblade.cli.main import main

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"jaxblade {jaxblade.__version__}"


def test_every_option_of_every_command_has_help_text():
    import argparse

    from jaxblade.cli.main import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    missing = [f"{name} {'/'.join(a.option_strings)}" for name, p in sub.choices.items() for a in p._actions
               if a.option_strings and not isinstance(a, argparse._HelpAction) and not a.help]
    missing += ["/".join(a.option_strings) for a in parser._actions
                if a.option_strings and not isinstance(a, (argparse._HelpAction, argparse._SubParsersAction))
                and not a.help]
    assert not missing, missing


@pytest.mark.slow
def test_monte_carlo_text_output_carries_its_standard_error(capsys):
    from jaxblade.cli.main import main

    argv = ["variance", "--method", "onera-superposed", "--realizations", "16", "--duration", "5",
            "--bins", "8", "--n-flap", "2", "--n-torsion", "1", "--n-elements", "2", "--no-progress"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert out.count("+-") == 2, out
    assert main(["variance", "--method", "onera-exact", "--bins", "8", "--azimuth-bins", "20"]) == 0
    assert "+-" not in capsys.readouterr().out  # an exact method has no sampling error


def test_text_units_follow_units_and_the_case(capsys):
    """modes' text in --units: the paper's blade defaults to the paper's units (Table 1's
    K_phi = 18.62 lb in/rad, Tang & Dowell 1995; 2.1038 N m/rad in SI), an SI case file
    to SI; --units overrides; the JSON carries both whatever the text. The one helper
    (cli/common.text_quantity) maps every SI key to its paper twin."""
    from jaxblade.cli.common import text_quantity
    from jaxblade.cli.main import main

    assert main(["modes", "--raw"]) == 0
    assert "K_phi = 18.6200 lb in/rad" in capsys.readouterr().out.splitlines()[0]
    assert main(["modes", "--raw", "--units", "si"]) == 0
    assert "K_phi = 2.1038 N m/rad" in capsys.readouterr().out.splitlines()[0]
    assert main(["modes", "--case", "examples/my_wing.toml"]) == 0
    assert "EI = 20000.0000 N m^2" in capsys.readouterr().out.splitlines()[0]
    assert main(["modes", "--case", "examples/my_wing.toml", "--units", "paper", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["EI_N_m2"] == pytest.approx(2.0e4) and d["EI_lb_in2"] == pytest.approx(2.0e4 / 0.0254**2 / 4.4482216152605)
    payload = {"peak_var_w_tip_m2": 1.0, "peak_var_w_tip_in2": 2.0, "sigma_phi_tip_rad": 3.0,
               "sigma_phi_tip_deg": 4.0, "K_phi_N_m_per_rad": 5.0, "K_phi_lb_in_per_rad": 6.0}
    assert text_quantity(payload, "peak_var_w_tip_m2", "paper") == (2.0, "in^2")
    assert text_quantity(payload, "peak_var_w_tip_m2", "si") == (1.0, "m^2")
    assert text_quantity(payload, "sigma_phi_tip_rad", "paper") == (4.0, "deg")
    assert text_quantity(payload, "K_phi_N_m_per_rad", "paper") == (6.0, "lb in/rad")

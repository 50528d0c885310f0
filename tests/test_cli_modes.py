import json
import subprocess
import sys

import pytest


def _run(*args):
    return subprocess.run([sys.executable, "-m", "jaxblade", *args], capture_output=True, text=True, timeout=300)


def test_modes_json_calibrated():
    r = _run("modes", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["frequencies_hz"][:2] == pytest.approx([10.0, 17.8], rel=1e-9)
    assert d["mode_labels"][:2] == ["flap 1", "torsion 1"]
    assert d["frequencies_hz"] == sorted(d["frequencies_hz"])
    assert len(d["mode_labels"]) == 5
    assert d["EI_N_m2"] > 0 and d["K_phi_N_m_per_rad"] > 0


def test_modes_raw_reports_table1_values():
    d = json.loads(_run("modes", "--raw", "--json").stdout)
    assert d["K_phi_N_m_per_rad"] == pytest.approx(2.1038, rel=1e-4)
    assert d["EI_N_m2"] == pytest.approx(6.461, rel=1e-3)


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


@pytest.mark.slow
def test_commands_keep_their_compiled_programs_unless_told_not_to(tmp_path):
    """The jaxblade command writes JAX's persistent compilation cache under
    $XDG_CACHE_HOME/jaxblade/xla; --no-cache and JAXBLADE_NO_CACHE=1 write nothing."""
    import os

    def run(*args, **env):
        e = {k: v for k, v in os.environ.items() if k not in ("JAXBLADE_NO_CACHE", "JAX_COMPILATION_CACHE_DIR")}
        e.update(env)
        p = subprocess.run([sys.executable, "-m", "jaxblade", *args, "modes", "--json"], capture_output=True,
                           text=True, env=e, timeout=300)
        assert p.returncode == 0, p.stderr[-2000:]
        return json.loads(p.stdout)

    off = tmp_path / "off"
    run("--no-cache", XDG_CACHE_HOME=str(off))
    run(XDG_CACHE_HOME=str(off), JAXBLADE_NO_CACHE="1")
    assert not (off / "jaxblade").exists()
    on = tmp_path / "on"
    first = run(XDG_CACHE_HOME=str(on))
    entries = list((on / "jaxblade" / "xla").glob("*-cache"))
    assert entries, "no compiled program was kept"
    second = run(XDG_CACHE_HOME=str(on))  # from the cache: the same numbers
    assert second["frequencies_hz"] == first["frequencies_hz"]

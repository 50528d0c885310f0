"""``jaxblade gust``: records to CSV and JSON, and its refusals."""

import csv
import json
import math
import os
import subprocess
import sys

import jax
import numpy as np
import pytest

from jaxblade.cli.main import main
from jaxblade.turbulence import spectra
from jaxblade.turbulence.synthesis import TimeGrid, synthesize_records


def _json(capsys, *args):
    rc = main(["gust", *args, "--json"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    return json.loads(out.out)


def test_flat_json_over_full_periods(capsys):
    """1 Hz bins at (i - 1/2) Hz: the record has period 2 s, over which its time mean
    square is exactly sum G df (the bins are orthogonal on the grid)."""
    d = _json(capsys, "--duration", "2", "--realizations", "3", "--seed", "4")
    assert d["units"] == "deg" and d["psd_units"] == "deg^2/Hz"
    assert len(d["t_s"]) == 1600 and d["t_s"][1] == pytest.approx(1 / 800, rel=1e-15)
    rec = np.asarray(d["records"])
    assert rec.shape == (3, 1600)
    np.testing.assert_allclose(d["target_variance"], 0.0027 * 40, rtol=1e-13)
    np.testing.assert_allclose(d["sample_variance"], d["target_variance"], rtol=1e-11)
    np.testing.assert_allclose(np.mean(rec**2, axis=1), 0.108, rtol=1e-11)


def test_records_are_the_solver_records_in_degrees(capsys):
    """The CLI's records are those of synthesize_records(PRNGKey(seed), r, ...) in rad,
    converted to deg: a solver drawing the same seed sees the same gust."""
    d = _json(capsys, "--duration", "0.5", "--realizations", "2", "--seed", "11", "--level", "0.004")
    grid = TimeGrid.from_duration(0.5, 1 / 800)
    x = synthesize_records(jax.random.PRNGKey(11), np.arange(2), grid, spectra.paper_alpha_g(0.004))
    np.testing.assert_allclose(np.asarray(d["records"]), np.degrees(np.asarray(x)), rtol=1e-14, atol=1e-16)


def test_direct_and_fft_methods_agree(capsys):
    a = _json(capsys, "--duration", "1", "--method", "direct", "--realizations", "2")
    b = _json(capsys, "--duration", "1", "--method", "fft", "--realizations", "2")
    assert a["method"] == "direct" and b["method"] == "fft"
    scale = np.sqrt(2 * 0.0027 * 1.0) * 40  # sum of the amplitudes, deg
    np.testing.assert_allclose(a["records"], b["records"], rtol=0, atol=1e-12 * scale)


def test_csv_atomic_and_equal_to_json(capsys, tmp_path):
    out = tmp_path / "g.csv"
    d = _json(capsys, "--duration", "0.25", "--realizations", "3", "--out", str(out))
    assert sorted(os.listdir(tmp_path)) == ["g.csv"]  # no temporary left behind
    with open(out) as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t_s", "r0_deg", "r1_deg", "r2_deg"]
    a = np.asarray(rows[1:], dtype=float)
    np.testing.assert_array_equal(a[:, 0], d["t_s"])
    np.testing.assert_array_equal(a[:, 1:].T, d["records"])  # repr round-trips exactly


@pytest.mark.slow
@pytest.mark.parametrize("spectrum, fn", [("dryden", spectra.dryden), ("von-karman", spectra.von_karman)])
def test_gust_spectra_target_variance(capsys, spectrum, fn):
    """The target is sum G(f_i) df: sigma^2 less the tail above the band, which for
    Dryden longitudinal is sigma^2 (1 - (2/pi) atan(2 pi F L / V))."""
    d = _json(capsys, "--spectrum", spectrum, "--sigma", "2", "--length-scale", "0.5", "--airspeed", "20",
              "--band-hz", "0", "200", "--bins", "4000", "--duration", "0.5", "--component", "lateral")
    assert d["units"] == "m/s" and d["psd_units"] == "(m/s)^2/Hz"
    f = (np.arange(4000) + 0.5) * 0.05
    np.testing.assert_allclose(d["target_variance"], np.sum(np.asarray(fn(f, 2.0, 0.5, 20.0, "lateral"))) * 0.05,
                               rtol=1e-12)
    assert d["target_variance"] < 4.0
    d = _json(capsys, "--spectrum", "dryden", "--sigma", "2", "--length-scale", "0.5", "--airspeed", "20",
              "--band-hz", "0", "200", "--bins", "4000", "--duration", "0.5")
    tail = 4.0 * (1 - 2 / math.pi * math.atan(2 * math.pi * 200 * 0.5 / 20))
    # midpoint rule on a convex integrand: error O(df^2 G''), far below the tail
    np.testing.assert_allclose(d["target_variance"], 4.0 - tail, rtol=1e-4)


def test_table_spectrum(capsys, tmp_path):
    t = tmp_path / "psd.txt"
    t.write_text("# f_hz, G\nf_hz,G\n0, 2.0\n20, 2.0\n40, 0.0\n")
    d = _json(capsys, "--spectrum", "table", "--table", str(t), "--duration", "0.5")
    # trapezoid-shaped G on 40 bins of 1 Hz: sum G df = 40 + 20 (exact for linear pieces)
    np.testing.assert_allclose(d["target_variance"], 2.0 * 20 + 1.0 * 20, rtol=1e-13)


def test_sweep(capsys):
    """The sweep's sample variance is its exact (Fresnel) mean square, close to the
    band variance level (F1 - F0)."""
    from ..turbulence.test_turbulence import _sweep_mean_cos2theta

    d = _json(capsys, "--spectrum", "sweep", "--duration", "3", "--dt", "0.000125", "--band-hz", "5", "40")
    assert d["method"] == "sweep" and d["units"] == "deg" and len(d["records"]) == 1
    np.testing.assert_allclose(d["target_variance"], 0.0027 * 35, rtol=1e-13)
    x = np.asarray(d["records"][0])
    exact = d["target_variance"] * (1 + _sweep_mean_cos2theta(5.0, 40.0, 3.0, 0.0))
    np.testing.assert_allclose(np.mean(x**2), exact, rtol=4 / x.size)


@pytest.mark.parametrize("args, name", [
    (["--dt", "0"], "--dt"),
    (["--dt", "-0.001"], "--dt"),
    (["--duration", "0"], "--duration"),
    (["--realizations", "0"], "--realizations"),
    (["--dt", "0.02"], "--band-hz"),  # 40 Hz above the Nyquist 25 Hz
    (["--level", "-1"], "--psd-deg2-hz"),  # --level: the old spelling of --psd-deg2-hz
    (["--psd-deg2-hz", "-1"], "--psd-deg2-hz"),
    (["--band-hz", "30", "10"], "--band-hz"),
    (["--spectrum", "dryden", "--sigma", "-1"], "--sigma"),
    (["--spectrum", "dryden", "--psd-deg2-hz", "1"], "--psd-deg2-hz"),
    (["--spectrum", "table"], "--table"),
    (["--method", "fft", "--dt", "0.0012345678901"], "method"),
    (["--spectrum", "sweep", "--realizations", "2"], "--realizations"),
    (["--sweep-s", "2"], "--sweep-s"),
    (["--spectrum", "sweep", "--sweep-s", "0"], "--sweep-s"),
])
def test_bad_input_exit_2_one_line(capsys, args, name):
    rc = main(["gust", *args])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.strip().count("\n") == 0 and name in err and "Traceback" not in err


@pytest.mark.parametrize("content, what", [("0 1\n20 -1\n40 1\n", "psd_table"),
                                           ("0 1\n30 1\n20 1\n40 1\n", "f_table_hz"),
                                           ("0 1 2\n40 1 2\n", "--table")])
def test_bad_table_files(capsys, tmp_path, content, what):
    t = tmp_path / "bad.txt"
    t.write_text(content)
    rc = main(["gust", "--spectrum", "table", "--table", str(t)])
    err = capsys.readouterr().err
    assert rc == 2 and what in err and err.strip().count("\n") == 0


@pytest.mark.slow
def test_subprocess_end_to_end(tmp_path):
    # a real process: exit 0, its JSON and its file (a refusal's exit 2 and one stderr
    # line through a real process: tests/cli/test_bad_input.py, gust-table-malformed;
    # --realizations 0 refused by name: test_bad_input_exit_2_one_line above)
    out = tmp_path / "a.csv"
    r = subprocess.run([sys.executable, "-m", "jaxblade", "gust", "--duration", "0.1", "--out", str(out), "--json"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert set(d) >= {"t_s", "records", "target_variance", "sample_variance"}
    assert out.exists()


ROTOR_CASE = ('[blade]\npreset = "tang-dowell-1995"\nn_flap = 2\nn_torsion = 1\nn_elements = 3\n\n'
              '[rotor]\nspeed_rad_s = 50.0\nadvance_ratio = 0.1\nturbulence = "rotational"\n'
              'sigma_m_s = 0.5\nlength_scale_m = 30.0\n')


@pytest.mark.slow
def test_rotor_case_records_are_the_solvers_field(tmp_path, capsys):
    # gust --case ROTOR: the hub's and the elements' records are turbulence.rotational's
    # (the same key, realizations and field grid); over 400 realizations the variance at
    # an instant is the field's kept variance within its sampling error
    import jax

    from jaxblade import casefile
    from jaxblade.aero.rotor import element_radii, tip_radius
    from jaxblade.cli.main import main
    from jaxblade.cli.output import KEYS
    from jaxblade.turbulence.rotational import body_fixed_gust, grid_for_rotor, sample_gusts

    f = tmp_path / "rotor.toml"
    f.write_text(ROTOR_CASE)
    out = tmp_path / "g.csv"
    assert main(["gust", "--case", str(f), "--duration", "0.01", "--realizations", "400", "--seed", "3",
                 "--out", str(out), "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert not set(r) - set(KEYS["gust"]) - {"case", "options"}
    case = casefile.to_case(casefile.load_case(str(f), figure=False))
    R = float(tip_radius(case))
    V = 0.1 * 50.0 * R
    field = grid_for_rotor(case.rotor, R, 1.0 / 800.0)
    t = np.asarray(r["t_s"])
    key = jax.random.PRNGKey(3)
    el = np.asarray(sample_gusts(key, np.arange(400), field, np.asarray(element_radii(case)), t, 50.0, V))
    hub = np.asarray(body_fixed_gust(key, np.arange(400), field, t, V))
    np.testing.assert_array_equal(np.asarray(r["element_records"]), np.transpose(el, (0, 2, 1)))
    np.testing.assert_array_equal(np.asarray(r["records"]), hub)
    assert r["target_variance"] == pytest.approx(float(field.variance()), rel=1e-15)
    for v in (np.var(hub[:, 0]), *np.var(el[:, 0, :], axis=0)):
        assert abs(v / r["target_variance"] - 1) < 4 * math.sqrt(2 / 400)  # 4 standard errors
    rows = out.read_text().splitlines()
    assert rows[0].split(",")[:5] == ["t_s", "r0_hub_m_s", "r0_element1_m_s", "r0_element2_m_s", "r0_element3_m_s"]
    # the file's field, not the options'; a case without a rotor is refused by name
    assert main(["gust", "--case", str(f), "--sigma", "2"]) == 2
    assert "--sigma" in capsys.readouterr().err
    plain = tmp_path / "plain.toml"
    plain.write_text('[blade]\npreset = "tang-dowell-1995"\n')
    assert main(["gust", "--case", str(plain)]) == 2
    assert "[rotor]" in capsys.readouterr().err

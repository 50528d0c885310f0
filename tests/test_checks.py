"""jaxblade.checks: every check refuses with an InputError that names the parameter (in
the caller's vocabulary: the API's names, or the command line's flags where the CLI
passes them), the value and what is allowed, and hands back the checked value."""

import math
import os

import numpy as np
import pytest

from jaxblade import checks
from jaxblade.errors import InputError


def refused(fn, *args, **kw):
    with pytest.raises(InputError) as e:
        fn(*args, **kw)
    return e.value


@pytest.mark.parametrize("bad", [True, "3", math.nan, math.inf, None, 1 + 2j])
def test_number_refuses_what_is_not_a_finite_real(bad):
    e = refused(checks.number, "u0", bad, lo=0.0)
    assert e.name == "u0" and e.value is bad and e.allowed == "a finite number >= 0"


def test_number_bounds_open_and_closed():
    assert checks.number("mu", 0.0, lo=0.0, hi=1.0, hi_open=True) == 0.0
    assert isinstance(checks.number("mu", np.float32(0.5), lo=0.0), float)
    assert refused(checks.number, "mu", 1.0, lo=0.0, hi=1.0, hi_open=True).name == "mu"
    assert refused(checks.number, "u0", 0.0, lo=0.0, lo_open=True, allowed="a speed > 0 (m/s)").allowed == "a speed > 0 (m/s)"


def test_numbers_points_at_the_first_bad_element():
    e = refused(checks.numbers, "table", [1.0, 2.0, -1.0, -2.0], lo=0.0)
    assert e.value == "-1.0 at index 2"
    np.testing.assert_array_equal(checks.numbers("table", [0.0, 2.0], lo=0.0), [0.0, 2.0])
    assert "at least one" in refused(checks.numbers, "table", [], lo=0.0).allowed


def test_integer_choice_flag_and_count():
    assert checks.integer("n_flap", 3, lo=1, hi=20) == 3
    for bad in (0, 21, 2.5, True, "3"):
        assert refused(checks.integer, "n_flap", bad, lo=1, hi=20).name == "n_flap"
    assert checks.optional_integer("chunk", None, lo=1) is None
    e = refused(checks.choice, "method", "onera-fast", ("onera-exact", "onera-mc"))
    assert e.allowed == "one of 'onera-exact', 'onera-mc'"
    assert checks.flag("json", True) is True and refused(checks.flag, "json", 1).name == "json"
    assert checks.count("n_bins", 8, 1, 10) == 8


def test_the_caller_names_the_parameters():
    assert refused(checks.seed, -1, "seed").name == "seed"
    assert refused(checks.seed, 2**31, "--seed").name == "--seed"
    e = refused(checks.mode_counts, 3, 0, prefix="")
    assert e.name == "n_torsion"
    assert refused(checks.mode_counts, 3, 2, 0, prefix="--").name == "--n-elements"
    assert refused(checks.band, 5.0, 5.0, "band_hz").name == "band_hz"
    names = ("band_hz", "bins", "bin_width_hz")
    assert refused(checks.bins_on_band, 0.0, 40.0, 4, 10.0, names=names).name == "bin_width_hz"
    assert refused(checks.bins_on_band, 0.0, 40.0, 0, names=names).name == "bins"
    assert refused(checks.bins_on_band, 40.0, 0.0, names=names).name == "band_hz"


def test_bins_on_band():
    names = ("band_hz", "bins", "bin_width_hz")
    assert checks.bins_on_band(0.0, 40.0, names=names) == 40  # 1 Hz bins by default
    assert checks.bins_on_band(0.0, 40.0, None, 2.5, names=names) == 16
    assert checks.bins_on_band(0.0, 40.0, "auto", names=names) == "auto"
    assert "dividing" in refused(checks.bins_on_band, 0.0, 40.0, None, 3.0, names=names).allowed


def test_time_step_and_duration_at_their_limits():
    assert checks.time_step(1.0 / 80.0, f_band_hi_hz=40.0, name="dt") == 1.0 / 80.0
    e = refused(checks.time_step, 1.0 / 79.0, f_band_hi_hz=40.0, name="dt")
    assert e.name == "dt" and "Nyquist" in e.allowed
    assert "two samples per period" in refused(checks.time_step, 0.1, f_model_hz=10.0, name="dt").allowed
    assert checks.duration(1.0, dt=0.01, period_s=1.0, name="duration_s") == 1.0
    assert "one cycle" in refused(checks.duration, 0.5, period_s=1.0, name="duration_s").allowed
    assert "one step" in refused(checks.duration, 0.001, dt=0.01, name="duration_s").allowed


def test_psd_and_bin_edges():
    np.testing.assert_array_equal(checks.psd([0.0, 1.5]), [0.0, 1.5])
    assert refused(checks.psd, [1.0, -0.5]).value == "-0.5 at index 1"
    assert checks.bin_edges("bin_edges_hz", (0.0, 1.0, 4.0), 2, 0.0, 4.0) == (0.0, 1.0, 4.0)
    assert refused(checks.bin_edges, "bin_edges_hz", (0.0, 2.0, 1.0), 2, 0.0).value == "3 edges"


def test_output_path(tmp_path):
    ok = tmp_path / "out.csv"
    assert checks.output_path(str(ok), name="--csv", suffixes=(".csv",)) == str(ok)
    assert "ending in .csv" in refused(checks.output_path, str(tmp_path / "out.txt"), name="--csv",
                                       suffixes=(".csv",)).allowed
    assert "not a directory" in refused(checks.output_path, str(tmp_path), name="--out").allowed
    assert "existing directory" in refused(checks.output_path, str(tmp_path / "no" / "x.csv"), name="--out").allowed
    assert "outside /proc" in refused(checks.output_path, "/proc/self/x", name="--out").allowed
    (tmp_path / "f").write_text("")
    assert "existing file" in refused(checks.output_path, str(tmp_path / "f"), name="--dir", kind="dir").allowed
    assert checks.output_path(str(tmp_path / "new" / "dir"), name="--dir", kind="dir") == os.path.join(
        str(tmp_path), "new", "dir")

"""The variance's mode-truncation check (jaxblade.analysis.truncation, issue 33: "a note,
not a silent result, when the modes asked for leave the variance's band unconverged by
more than 1 %").

The reference is a much larger basis (12 flap, 3 torsion modes), not the check's own
CHECK_MODES more: nested Ritz bases only lower the k-th frequency, so the check's amount
is at most the error against the large basis, and where that error in the band is over
1 % the check must say so."""

import dataclasses
import json
import math

import numpy as np
import pytest

import jaxblade as jb
from jaxblade.analysis import truncation as tr
from jaxblade.casefile import load_case, to_case
from jaxblade.cli.main import main

BIG = dict(n_flap=12, n_torsion=3)


def _sized(case, **kw):
    return dataclasses.replace(case, sizes=dataclasses.replace(case.sizes, **kw))


def _error_in_band(case, top_hz):
    """f_k / f_k(BIG basis) - 1 over the BIG basis's modes up to top_hz that the case's basis has."""
    f = np.sort(np.asarray(jb.modes(case).frequencies_hz))
    ref = np.sort(np.asarray(jb.modes(_sized(case, **BIG)).frequencies_hz))
    k = min(int(np.sum(ref <= top_hz)), f.size)
    return float(np.max(f[:k] / ref[:k] - 1.0))


def test_band_top_is_the_input_band_plus_one_sideband():
    c = jb.default_case()
    assert tr.band_top_hz(c, {}) == pytest.approx(float(c.gust.f_hi_hz) + float(c.flow.omega) / (2 * math.pi))
    rot = {"rotational": {"max_input_frequency_rad_s": 2 * math.pi * 70.0}}
    assert tr.band_top_hz(c, rot) == pytest.approx(70.0 + float(c.flow.omega) / (2 * math.pi))
    assert tr.band_top(c, {})[1].startswith("the gust band's top")
    assert tr.band_top(c, rot)[1].startswith("the field's highest input frequency")


@pytest.mark.slow
def test_strip_at_1125_rpm_with_its_high_flap_modes_in_the_band_is_noted():
    """The strip example (6 flap, 1 torsion modes) at 1125 rpm: flap 5 and 6 some per cent
    high (issue 33). A gust band up to 240 Hz reaches them (flap 6 at 231 Hz, 4 % high; the next mode,
    285 Hz, above the band): the check finds more than 1 %,
    at most the error against the large basis, and says so; the default 0-40 Hz band
    reaches only the lowest modes, converged."""
    strip = to_case(load_case("examples/rotor_blade.toml", figure=False))
    strip = dataclasses.replace(_sized(strip, n_flap=6, n_torsion=1),
                                rotor=dataclasses.replace(strip.rotor, speed=1125 * math.pi / 30))
    low = tr.band_truncation(strip)
    assert low["converged"] is True and low["note"] is None
    assert 0.0 <= low["truncation_rel"] <= _error_in_band(strip, low["band_top_hz"]) + 1e-12
    wide = dataclasses.replace(strip, gust=dataclasses.replace(strip.gust, f_hi_hz=240.0))
    hi = tr.band_truncation(wide)
    err = _error_in_band(wide, hi["band_top_hz"])
    assert err > 0.01
    assert tr.TRUNCATION_TOL < hi["truncation_rel"] <= err + 1e-12
    assert hi["converged"] is False and hi["modes_missing"] == 0
    assert "unconverged in the modes" in hi["note"] and "6 flap and 1 torsion" in hi["note"]


@pytest.mark.slow
def test_a_band_beyond_the_basis_is_noted():
    """One flap and one torsion mode of the paper's blade (10.0, 17.8 Hz): flap 2 (64 Hz)
    is outside the basis. A 0-100 Hz gust band reaches it: a mode missing, noted."""
    c = _sized(jb.default_case(), n_flap=1, n_torsion=1)
    assert tr.band_truncation(c)["converged"] is True
    d = tr.band_truncation(dataclasses.replace(c, gust=dataclasses.replace(c.gust, f_hi_hz=100.0)))
    assert d["modes_missing"] == 1 and d["converged"] is False and "beyond the basis" in d["note"]


@pytest.mark.slow
def test_the_variance_carries_it_in_its_json(capsys):
    """The smallest variance run (1 flap, 1 torsion mode, 1 element, 2 bins, 4 azimuths)
    with a band beyond its basis: info.mode_truncation says converged false, and the
    text output prints the note. Slow: it compiles an onera-exact solve (over 20 s on 2
    busy cores), the only way to see the check in the command's output."""
    argv = ["variance", "--n-flap", "1", "--n-torsion", "1", "--n-elements", "1", "--bins", "2",
            "--azimuth-bins", "4", "--band-hz", "0", "100"]
    assert main(argv + ["--json"]) == 0
    t = json.loads(capsys.readouterr().out)["info"]["mode_truncation"]
    assert t["converged"] is False and t["modes_missing"] == 1 and t["band_top_hz"] == pytest.approx(108.0)
    assert main(argv) == 0
    assert "note: unconverged in the modes" in capsys.readouterr().out

"""The rotor-vs-simulation report (jaxblade.report.rotor_comparison, docs/rotor.md).

Checks: the matching rule (the simulation's u0, mu, Omega follow from the rotor's numbers
at r_ref = 0.75 R_tip; the same blade, air and gust); the nonrotating-structure switch
gives the structure at rest exactly (the simulation's frequencies, bit for bit) and the
rotating one is stiffer in flap; far out on the hub (a uniform stream along the blade) the rotor's frozen hover system is
the paper's at the blade's own speed (and the 0.75 R_tip rule then matches a station off
the blade); the --quick path writes its table, JSON and figure.
"""

import dataclasses
import json
import math

import numpy as np
import pytest

import jax

import jaxblade as jb
from jaxblade.aero.rotor import MAX_ADVANCE_RATIO, R_REF_FRACTION
from jaxblade.systems.build import rotor_case
from jaxblade.report import rotor_comparison as rc
from jaxblade.systems.build import onera_system


@pytest.mark.slow
@pytest.mark.parametrize("key,label,file,over,rot", rc.BLADES[:2])
def test_matching_rule(key, label, file, over, rot):
    c = rc.blade_case(file, over, 0.1, 4, rot)
    s = rc.matched_simulation(c)
    R_tip = float(c.rotor.hub_radius) + float(c.blade.R)
    r_ref = R_REF_FRACTION * R_tip
    Om = float(c.rotor.speed)
    assert s.rotor is None
    assert float(s.flow.u0) == pytest.approx(Om * r_ref, rel=1e-15)
    assert float(s.flow.mu) == pytest.approx(0.1 * R_tip / r_ref, rel=1e-15)
    assert float(s.flow.omega) == Om
    assert float(s.flow.rho) == float(c.flow.rho)
    assert s.blade is c.blade and s.gust is c.gust and s.onera is c.onera
    # the matched stream's extremes at r_ref are the rotor's there: Omega_R r_ref +- mu_R Omega_R R_tip
    assert float(s.flow.u0) * (1 + float(s.flow.mu)) == pytest.approx(Om * r_ref + 0.1 * Om * R_tip, rel=1e-14)
    # the structure at rest under the rotor's aerodynamics is the simulation's, bit for bit
    n = rc.nonrotating_structure(c)
    f_rest = np.asarray(jb.natural_frequencies(n.blade, n.sizes, n.rotor)[0])
    f_sim = np.asarray(jb.natural_frequencies(s.blade, s.sizes, None)[0])
    assert np.array_equal(f_rest, f_sim)
    f_rot = np.asarray(jb.natural_frequencies(c.blade, c.sizes, c.rotor)[0])
    assert f_rot[0] > 1.05 * f_sim[0]  # centrifugal stiffening of the first flap mode


@jax.jit
def _hover_AB(c):
    return onera_system(c).AB(c.flow.u0, 0.0)


@pytest.mark.slow
def test_far_hub_limit():
    # Hover, the hub 1e4 blade lengths out, the structure at rest: every element meets
    # Omega_R r_l = Omega_R (h + R/2) (1 + O(R/h)), so the rotor's frozen system is the
    # paper's at u0 = Omega_R (h + R/2), to O(R/h) = 1e-4: the same poles, and the gust
    # input in the ratio U_ref / u0 of the rotor's gust lift a0 rho b U_l U_ref alpha_G to
    # the paper's a0 rho b u0^2 alpha_G. The 0.75 R_tip rule itself matches a station
    # that is then far inboard of the blade, at 0.75 of the blade's speed.
    c0 = rc.blade_case("rotating_paper_blade.toml", {}, 0.0, 4)
    R = float(c0.blade.R)
    hub = 1e4 * R
    speed = 20.0 / (hub + R / 2)
    c = rc.nonrotating_structure(dataclasses.replace(c0, rotor=dataclasses.replace(c0.rotor, hub_radius=hub,
                                                                                      speed=speed)))
    A_r, B_r = (np.asarray(x) for x in _hover_AB(rotor_case(c)))
    at_blade = dataclasses.replace(rc.matched_simulation(c), flow=dataclasses.replace(rc.matched_simulation(c).flow,
                                                                                      u0=20.0, mu=0.0))
    A_s, B_s = (np.asarray(x) for x in _hover_AB(at_blade))
    e_r, e_s = (np.sort_complex(np.linalg.eigvals(a)) for a in (A_r, A_s))
    assert np.max(np.abs(e_r - e_s) / np.abs(e_s)) < 1e-3
    u_ref = R_REF_FRACTION * speed * (hub + R)
    assert np.max(np.abs(B_r - B_s * u_ref / 20.0)) < 1e-3 * np.max(np.abs(B_s))
    A_m = np.asarray(_hover_AB(dataclasses.replace(rc.matched_simulation(c), flow=dataclasses.replace(
        rc.matched_simulation(c).flow, mu=0.0)))[0])
    e_m = np.sort_complex(np.linalg.eigvals(A_m))
    assert np.max(np.abs(e_m - e_r) / np.abs(e_r)) > 0.1  # the circulation poles at 0.75-0.78 of the rotor's


def test_advance_ratio_option_is_checked_before_any_run(tmp_path, capsys):
    # the cruise table's option (--advance-ratio, repeatable): beyond the rotor's range, refused by name
    with pytest.raises(SystemExit) as exc:
        rc.main(["--advance-ratio", "0.3", "--advance-ratio", "0.7", "--out", str(tmp_path)])
    assert exc.value.code == 2 and "--advance-ratio 0.7" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())
    assert all(0 < mu <= MAX_ADVANCE_RATIO for mu in rc.CRUISE)


@pytest.mark.slow
def test_quick_path(tmp_path):
    assert rc.main(["--quick", "--blade", "paper", "--out", str(tmp_path)]) == 0
    comp = json.loads((tmp_path / "rotor_comparison.json").read_text())
    (b,) = comp["blades"]
    assert b["advance_ratio"] == rc.QUICK["advance_ratios"][0]
    assert b["simulation"]["u0_m_s"] == pytest.approx(b["rotor"]["speed_rad_s"] * b["rotor"]["reference_radius_m"])
    for name in rc.RUNS:
        for k in ("sigma_w_tip_m", "sigma_phi_tip_deg"):
            v = np.asarray(b["runs"][name][k])
            assert v.shape == (rc.QUICK["n_azimuth"],) and np.all(np.isfinite(v)) and np.all(v > 0)
    md = (tmp_path / "rotor_comparison.md").read_text()
    assert md.count("| paper | 0.1 |") == len(rc.RUNS) + 1  # the matching row and the three runs
    assert (tmp_path / "rotor_vs_simulation.png").stat().st_size > 10_000
    assert not math.isnan(b["frequencies_hz"]["rotating"][0])

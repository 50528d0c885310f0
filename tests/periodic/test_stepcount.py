"""The time step's reading of a stable Floquet verdict (jaxblade.periodic.stepcount):
RK4's numerical damping of an undamped mode against its amplification polynomial
evaluated here, and the verdict's note on the paper's blade at cruise (docs/rotor.md,
"Convergence at cruise": sigma_F of 4 flap / 2 torsion modes at mu_R 0.3 is -0.444 1/s
at the default 348 steps a period, -0.0978 at 3200, where a top-of-basis mode is the
slowest decay)."""

import dataclasses
import math

import numpy as np
import pytest

from jaxblade.periodic.stepcount import FLOQUET_STEP_FRACTION, floquet_step_check, rk4_damping_rate
from jaxblade.report.rotor_comparison import blade_case
from jaxblade.systems.build import rotor_case


def test_rk4_damping_rate_is_the_amplification_polynomials():
    """-ln|R(i h omega)| / h with R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 evaluated as a
    complex polynomial here, and the small-step limit y^6 / (144 h)."""
    for omega, h in ((100.0, 1e-3), (2 * math.pi * 60.0, 0.125 / 348), (5.0, 0.01), (900.0, 1e-3)):
        z = 1j * omega * h
        R = 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
        assert rk4_damping_rate(omega, h) == pytest.approx(-math.log(abs(R)) / h, rel=1e-10)
    y, h = 0.01, 1e-4
    assert rk4_damping_rate(y / h, h) == pytest.approx(y**6 / (144 * h), rel=1e-4)


def test_a_stable_verdict_says_whether_it_is_converged_in_the_step():
    """The paper's blade, 4 flap / 2 torsion modes, 8 elements, mu_R 0.3: at the default
    348 steps a period RK4 damps the top mode by far more than |sigma_F| = 0.444 1/s
    (not converged: a note that names the step count), at 3200 steps by far less than
    0.1 of 0.0978 (converged); an unstable verdict is not judged here."""
    c = blade_case("rotating_paper_blade.toml", {}, 0.3, 16)
    case = rotor_case(dataclasses.replace(c, sizes=dataclasses.replace(c.sizes, n_flap=4, n_torsion=2, n_elements=8)))
    coarse = floquet_step_check(case, 348, -0.444)
    fine = floquet_step_check(case, 3200, -0.0978)
    print("RK4 damping of the top mode (1/s): 348 steps", coarse["floquet_rk4_damping_per_s"],
          "3200 steps", fine["floquet_rk4_damping_per_s"])
    assert coarse["floquet_converged_in_step"] is False and "348 steps" in coarse["floquet_note"]
    assert coarse["floquet_rk4_damping_per_s"] > 0.444
    assert fine["floquet_converged_in_step"] is True and "floquet_note" not in fine
    assert fine["floquet_rk4_damping_per_s"] < FLOQUET_STEP_FRACTION * 0.0978
    assert floquet_step_check(case, 348, 0.3)["floquet_converged_in_step"] is None
    assert np.isfinite(floquet_step_check(case, 348, -math.inf)["floquet_rk4_damping_per_s"])

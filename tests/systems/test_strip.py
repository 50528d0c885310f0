"""The semichord b and the elastic axis a along the span (issue 15): station tables of
b and a through the classical model (per quadrature station, C and S at the local
k = omega b(x) / U), the ONERA model (per element, at its midpoint) and case files."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
import scipy.special

import jaxblade
from jaxblade.compiled import jitted
from jaxblade.casefile import CaseFileError, load_case, to_case
from jaxblade.params import Flow, Sizes
from jaxblade.structure import structural_matrices
from jaxblade.structure.shapes import modal_basis
from jaxblade.systems.classical import PulsatingStream, assemble_classical
from jaxblade.systems.build import bin_aero, classical_system
from jaxblade.systems.onera import StateLayout, assemble_onera
from jaxblade.systems.build import onera_system
from jaxblade.systems.strip import blade_strip

from ..test_general_blade import EXAMPLES, OWN, _write

R01 = np.array([0.0, 1.0])


def _hale(n_flap=3, n_torsion=2, **blade):
    """The HALE wing of examples/hale_wing.toml (3 flap + 2 torsion modes), its blade
    fields replaced by ``blade``."""
    c = to_case(load_case(EXAMPLES / "hale_wing.toml", figure=False))
    b = dataclasses.replace(c.blade, **blade) if blade else c.blade
    return dataclasses.replace(c, blade=b, sizes=Sizes(n_flap=n_flap, n_torsion=n_torsion, n_elements=8))


#: the HALE wing's classical flutter search (the grid only brackets, brentq refines): one
#: grid for every search of the module, so that each blade structure compiles once
HALE_SEARCH = dict(u_min=5.0, u_max=80.0, n_grid=40)


@pytest.fixture(scope="module")
def hale_flutter():
    """The uniform HALE wing's classical (p-k) flutter, searched once for the module."""
    return jaxblade.flutter(_hale(), "classical", **HALE_SEARCH)


#: a tapered HALE wing: the chord falling linearly from 1.2 m to 0.8 m (b 0.6 -> 0.4 m,
#: the same planform area), the elastic axis moving from midchord to 0.2 b ahead of it
TAPER = dict(r_stations=R01, b=np.array([0.6, 0.4]), a=np.array([0.0, -0.2]))


# ------------------------------------------------------------ (a) constant tables


def _constant_tables(case):
    b = case.blade
    return dataclasses.replace(case, blade=dataclasses.replace(
        b, r_stations=R01, b=np.full(2, float(b.b)), a=np.full(2, float(b.a))))


@pytest.mark.slow
def test_constant_tables_are_the_uniform_blade_systems():
    """b and a given as constant tables (the per-station and per-element code path)
    assemble the uniform blade's systems (the paper's default case) to 1e-12: the
    classical A(t) and gust forcing at a bin (C, S per station) and the ONERA load
    Jacobian (b, a per element)."""
    c0 = jaxblade.default_case(n_bins=4)
    c1 = _constant_tables(c0)
    assert not c0.blade.spanwise_section and c1.blade.spanwise_section
    s0, s1 = (jitted(classical_system)(c) for c in (c0, c1))
    assert np.ndim(s0.b) == 0 and s1.b.shape == (c0.sizes.n_quad,)
    b0, b1 = (jitted(bin_aero)(c) for c in (c0, c1))  # (eagerly, each operation compiles alone)
    assert b1.C.shape == (4, c0.sizes.n_quad)
    i = 2
    A_and_B = jax.jit(lambda s, bi, t: (s.A(t, bi.C, bi.omega), s.b_gust(t, bi)))
    for t in (0.0, 0.037):
        (A0, g0), (A1, g1) = (A_and_B(s, jax.tree_util.tree_map(lambda v: v[i], ba), t)
                              for s, ba in ((s0, b0), (s1, b1)))
        A0, A1, g0, g1 = map(np.asarray, (A0, A1, g0, g1))
        np.testing.assert_allclose(A1, A0, rtol=1e-12, atol=1e-12 * np.max(np.abs(A0)))
        np.testing.assert_allclose(g1, g0, rtol=1e-12, atol=1e-12 * np.max(np.abs(g0)))
    o0, o1 = (jitted(onera_system)(c) for c in (c0, c1))
    for name in ("J0", "J1", "J2", "J3"):
        x, y = np.asarray(getattr(o0, name)), np.asarray(getattr(o1, name))
        np.testing.assert_allclose(y, x, rtol=1e-12, atol=1e-12 * np.max(np.abs(x)), err_msg=name)


@pytest.mark.slow
def test_constant_tables_are_the_uniform_blade_variance():
    """... and the same variances, classical-exact and onera-exact (the paper's case at
    2 flap + 1 torsion modes and 2 elements, 2 gust bins, 4 azimuth bins: the code path,
    not the size, is the fact), to 1e-12."""
    c0 = jaxblade.default_case(n_bins=2, n_flap=2, n_torsion=1, n_elements=2)
    c1 = _constant_tables(c0)
    for method in ("classical-exact", "onera-exact"):
        r0, r1 = (jaxblade.variance(c, method, n_azimuth=4) for c in (c0, c1))
        for name in ("var_w", "var_phi"):
            v0, v1 = np.asarray(getattr(r0, name)), np.asarray(getattr(r1, name))
            assert np.all(v0 > 0)
            np.testing.assert_allclose(v1, v0, rtol=1e-12, atol=0, err_msg=f"{method} {name}")


@pytest.mark.slow
def test_constant_tables_are_the_uniform_blade_flutter(hale_flutter):
    """... and the same flutter speeds to 1e-12 (relative, far below the search's
    xtol: the two paths give the same function of u0): classical (p-k) on the HALE
    wing, ONERA on the paper's blade (its divergence at 53.23 m/s)."""
    for model, c0, kw in (("classical", _hale(), HALE_SEARCH), ("onera", jaxblade.default_case(), {})):
        c1 = _constant_tables(c0)
        f0 = hale_flutter if model == "classical" else jaxblade.flutter(c0, model, **kw)
        f1 = jaxblade.flutter(c1, model, **kw)
        assert f0.flutter_speed_m_s is not None, model
        assert abs(f1.flutter_speed_m_s / f0.flutter_speed_m_s - 1) < 1e-12, model
        # (the paper's blade diverges under ONERA: frequency 0)
        assert abs(f1.flutter_frequency_hz - f0.flutter_frequency_hz) <= 1e-12 * max(f0.flutter_frequency_hz, 1.0)


def test_strip_takes_the_section_per_station_and_element():
    """The strip's section: scalars for one section, else b, a interpolated at the
    Gauss stations and at the element midpoints (0.6 -> 0.4 m linearly)."""
    c = _hale(**TAPER)
    s = jitted(blade_strip)(c)
    assert np.ndim(jitted(blade_strip)(_hale()).b) == 0
    mid = (np.arange(8) + 0.5) / 8
    np.testing.assert_allclose(np.asarray(s.b_el), 0.6 - 0.2 * mid, rtol=1e-14)
    np.testing.assert_allclose(np.asarray(s.a_el), -0.2 * mid, atol=1e-15)
    assert s.b.shape == (c.sizes.n_quad,) and float(s.b.min()) > 0.4 and float(s.b.max()) < 0.6


# ------------------------------------------------------------ (b) tapered flutter, an independent method


def _theodorsen_scipy(k):
    h0, h1 = scipy.special.hankel2(0, k), scipy.special.hankel2(1, k)
    return h1 / (h1 + 1j * h0)


def _k_method_flutter(case, n_strips=400):
    """Classical flutter of ``case`` by the k-method (V-g; an independent second method):
    the generalized harmonic aerodynamic matrix Q(k) by a direct midpoint sum over
    ``n_strips`` spanwise strips, each with its own b, a and Theodorsen's C at its own
    k b(x)/b_ref (scipy's Hankel functions), Theodorsen's section loads written out
    here; K q (1 + i g) = omega^2 (M + Q(k)) q, flutter where the damping g of a branch
    crosses zero. Returns (U_F m/s, omega_F rad/s)."""
    blade, sizes = case.blade, case.sizes
    st = structural_matrices(blade, sizes)
    M, K = np.asarray(st.M), np.asarray(st.K)
    basis = modal_basis(blade, sizes)
    x = (np.arange(n_strips) + 0.5) / n_strips
    psi, th = np.asarray(basis.flap(jnp.asarray(x))), np.asarray(basis.torsion(jnp.asarray(x)))
    nf, nt = sizes.n_flap, sizes.n_torsion
    R, rho = float(blade.R), float(case.flow.rho)
    bx = np.interp(x, blade.r_stations, blade.b)
    ax = np.interp(x, blade.r_stations, blade.a)
    Pw = np.concatenate([R * psi, np.zeros((n_strips, nt))], axis=1)  # w (m) per q
    Pp = np.concatenate([np.zeros((n_strips, nf)), th], axis=1)  # phi (rad) per q
    b_ref = 0.5

    def Q_hat(k):
        # harmonic motion e^{i omega t} at omega = 1: U = b_ref / k; loads per unit q
        U, iw = b_ref / k, 1j
        C = _theodorsen_scipy(k * bx / b_ref)[:, None]
        w, p = Pw, Pp
        wd, pd, wdd, pdd = iw * w, iw * p, -w, -p
        qc = U * p - wd + bx[:, None] * (0.5 - ax[:, None]) * pd  # 3/4-chord normal velocity
        b_, a_ = bx[:, None], ax[:, None]
        L = np.pi * rho * b_**2 * (-wdd + U * pd - b_ * a_ * pdd) + 2 * np.pi * rho * b_ * U * C * qc
        Mea = (np.pi * rho * b_**2 * (-b_ * a_ * wdd - U * b_ * (0.5 - a_) * pd - b_**2 * (0.125 + a_**2) * pdd)
               + b_ * (0.5 + a_) * 2 * np.pi * rho * b_ * U * C * qc)
        return R / n_strips * (Pw.T @ L + Pp.T @ Mea)  # Q_ij: generalized force i per unit q_j

    def branches(k):
        lam = scipy.linalg.eigvals(np.linalg.solve(K, M + Q_hat(k)))  # (1 + i g) / omega^2
        lam = lam[np.argsort(-lam.real)]
        return lam.imag / lam.real, 1.0 / np.sqrt(lam.real)

    # every branch's crossings of g = 0 to g > 0 as k falls; the flutter point is the one
    # at the lowest speed U = omega b_ref / k (k falling is not U rising across branches)
    ks = np.geomspace(3.0, 0.05, 120)
    g_prev, _ = branches(ks[0])
    found = []
    for k0, k1 in zip(ks[:-1], ks[1:]):
        g1, _ = branches(k1)
        for j in np.flatnonzero((g_prev < 0) & (g1 >= 0)):
            kf = scipy.optimize.brentq(lambda k: branches(k)[0][j], k1, k0, xtol=1e-14, rtol=1e-13)
            om = branches(kf)[1][j]
            found.append((om * b_ref / kf, om))
        g_prev = g1
    if found:
        return min(found)
    raise AssertionError("no flutter crossing")


@pytest.mark.slow
def test_tapered_wing_flutter_against_a_direct_strip_sum(hale_flutter):
    """A tapered HALE wing (chord 1.2 -> 0.8 m, the elastic axis moving forward): our
    classical p-k flutter (Gauss quadrature, C per station) against the k-method on a
    direct 400-strip sum of Theodorsen's loads written out in the test. Both solve the
    same harmonic flutter determinant at the crossing, so they must agree to the
    strip sum's O(1/n^2). Seen: ours 39.40870 m/s, 22.79611 rad/s; the k-method
    39.40868 m/s, 22.79612 rad/s with 400 strips (39.40860 with 200: the O(1/n^2)
    error, 6.5e-7 and 2.6e-6); the uniform wing of the same area 32.51 m/s."""
    c = _hale(**TAPER)
    ours = jaxblade.flutter(c, "classical", **HALE_SEARCH)
    U, om = _k_method_flutter(c)
    assert abs(ours.flutter_speed_m_s / U - 1) < 1e-5, (ours.flutter_speed_m_s, U)
    assert abs(ours.flutter_frequency_hz * 2 * np.pi / om - 1) < 1e-5, (ours.flutter_frequency_hz * 2 * np.pi, om)
    # the taper moves it: not the uniform wing's speed (same planform area)
    assert abs(ours.flutter_speed_m_s / hale_flutter.flutter_speed_m_s - 1) > 0.05


@pytest.mark.slow
def test_k_method_reproduces_the_uniform_wing(hale_flutter):
    """The second method itself, on the uniform HALE wing (b, a as constant tables for
    its interpolation), against our p-k."""
    U, _ = _k_method_flutter(_constant_tables(_hale()))
    assert abs(hale_flutter.flutter_speed_m_s / U - 1) < 1e-5


# ------------------------------------------------------------ (c) ONERA elements -> the span integrals


@jax.jit
def _onera_jacobian(strip, onera, u0):
    """The ONERA elements' load Jacobian at u0, Udot = 0 (one program per strip size)."""
    return assemble_onera(strip, onera, u0).jacobian(u0, 0.0)


def _static_onera(strip, onera, u0):
    """The ONERA elements' static aerodynamic stiffness per Phi (n_dof, nt) and load
    per unit theta0 (n_dof,), N*m: the circulation at its steady state."""
    J = np.asarray(_onera_jacobian(strip, onera, u0))
    lay = StateLayout.of_strip(strip)
    nd = strip.n_dof
    g = np.arange(lay.gamma.start, lay.gamma.stop)
    cols = np.r_[np.arange(lay.phi.start, lay.phi.stop), J.shape[1] - 1]
    Jd, Jg = J[:nd], J[nd:]
    out = Jd[:, cols] - Jd[:, g] @ np.linalg.solve(Jg[:, g], Jg[:, cols])
    return out[:, :-1], out[:, -1]


@jax.jit
def _classical_static_parts(strip, u0):
    """(K - Ks, M^-1 F, M) of the classical model at C = 1 (one program per strip size)."""
    sys = assemble_classical(strip, PulsatingStream.of(strip.b, Flow(u0=u0, mu=0.0, rho=strip.rho)))
    J = sys.section(0.0, 1.0 + 0.0j, 0.0)
    Mtot, _, K = sys._generalized(J)
    return K - sys.Ks, jnp.real(sys._forcing(J, J[..., 6])), Mtot  # M^-1 F, and M is the dof mass


def _static_classical(strip, u0):
    """The classical model's quasi-steady (C = 1) static stiffness per Phi and load per
    theta0 (the span integrals by Gauss quadrature, b and a per station)."""
    Ka, f, Mtot = (np.asarray(x) for x in _classical_static_parts(strip, u0))
    nf = strip.n_flap
    return -Ka[:, nf:], Mtot @ f[strip.n_dof:]


@pytest.mark.slow
def test_onera_elements_converge_to_the_classical_span_integrals():
    """In the quasi-steady limit (the static loads; a0 = 2 pi) the ONERA model's NN
    elements, each at its midpoint's b, a and kinematics, converge to the classical
    span integrals (Gauss, b and a per station) of the tapered wing as NN grows,
    second order (the midpoint rule)."""
    u0 = 20.0
    onera = jaxblade.params.Onera(a0=2 * np.pi)
    errs = []
    for NN in (4, 8, 16):
        c = _hale(**TAPER)
        c = dataclasses.replace(c, sizes=dataclasses.replace(c.sizes, n_elements=NN))
        s = jitted(blade_strip)(c)
        Ko, fo = _static_onera(s, onera, u0)
        Kc, fc = _static_classical(s, u0)
        errs.append(max(np.max(np.abs(Ko - Kc)) / np.max(np.abs(Kc)), np.max(np.abs(fo - fc)) / np.max(np.abs(fc))))
    errs = np.array(errs)
    ratios = errs[:-1] / errs[1:]
    assert np.all(ratios > 3.5), (errs, ratios)  # seen: 4.4, 4.1 (0.054, 0.012, 0.0030)
    assert errs[-1] < 4e-3, errs


# ------------------------------------------------------------ case files: the station keys


TAPERED_OWN = OWN.replace("semichord_m = 0.25\n", "").replace("ea_aft_of_midchord = 0.0\n", "") + (
    "[blade.stations]\nr_over_R = [0.0, 0.5, 1.0]\nsemichord_m = [0.3, 0.25, 0.2]\n"
    "ea_aft_of_midchord = [0.0, -0.1, -0.2]\n")


def test_case_file_semichord_and_axis_tables(tmp_path):
    c = to_case(load_case(_write(tmp_path, TAPERED_OWN), figure=False))
    np.testing.assert_array_equal(np.asarray(c.blade.b), [0.3, 0.25, 0.2])
    np.testing.assert_array_equal(np.asarray(c.blade.a), [0.0, -0.1, -0.2])
    assert c.blade.spanwise_section and c.blade.b_min == 0.2


@pytest.mark.parametrize("text, key", [
    (TAPERED_OWN.replace("[0.0, -0.1, -0.2]", "[0.0, -0.1, -1.2]"), "blade.stations.ea_aft_of_midchord"),
    (TAPERED_OWN.replace("[0.3, 0.25, 0.2]", "[0.3, 0.0, 0.2]"), "blade.stations.semichord_m"),
    (TAPERED_OWN.replace("[0.3, 0.25, 0.2]", "[0.3, 0.2]"), "blade.stations.semichord_m"),
    (TAPERED_OWN.replace("[blade]\n", "[blade]\nsemichord_m = 0.25\n", 1), "blade.stations.semichord_m"),
    (TAPERED_OWN + "[flow]\nk_omega = 0.3\n", "flow.k_omega"),
    (TAPERED_OWN.replace("semichord_m = [0.3, 0.25, 0.2]", "semichord_m = [0.3, 0.25, 0.01]").replace(
        "cg_ahead_of_ea_m = 0.0\n", "") + "cg_ahead_of_ea_m = [0.0, 0.0, -0.03]\n", "blade (Blade.e)"),
])
def test_case_file_station_section_refused(tmp_path, text, key):
    with pytest.raises(CaseFileError, match=key.replace("(", r"\(").replace(")", r"\)")):
        to_case(load_case(_write(tmp_path, text), figure=False))


@pytest.mark.slow
def test_cli_lift_refuses_a_semichord_table(tmp_path, capsys):
    """``lift`` computes one section: a case file's semichord table is an error naming it."""
    from jaxblade.cli.main import main
    f = str(_write(tmp_path, TAPERED_OWN + "[flow]\ntheta0_deg = 2.0\n"))
    assert main(["lift", "--case", f]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "blade.stations.semichord_m" in err and "one section" in err

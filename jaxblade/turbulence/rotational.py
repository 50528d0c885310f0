"""Rotationally sampled turbulence: a frozen field of vertical gust velocity over a rotor
disk, sampled by the moving blade elements (blade-fixed) or at the hub (body-fixed).

Conventions (SI, float64; docs/model.md section 4.1)
---------------------------------------------------
Disk-plane axes: x downstream (the free stream flows along +x past the hub), y to the
advancing side; w is the velocity component normal to the disk (m/s). The azimuth
psi = Omega_R t + psi0 (rad) is 0 downstream and the blade advances at psi = 90 deg
(counter-clockwise seen from above, x towards y). An element at radius r (m, from
the rotation axis) sits at r (cos psi, sin psi) in the hub frame; the air, and the
frozen field with it, moves past at the forward speed V (m/s) along +x, so in the
air's frame the element is at

    X(t) = (r cos psi(t) - V t,  r sin psi(t))                         (m)

and samples w_r(t) = w(X(t)). The hub (r = 0) samples the body-fixed gust
w_G(t) = w(-V t, 0): Taylor's frozen turbulence at V.

The field (isotropic turbulence, intensity sigma_w (m/s), integral scale L (m))
--------------------------------------------------------------------------------
The isotropic spectrum tensor (Batchelor 1953, The Theory of Homogeneous Turbulence,
eq. 3.4.13) Phi_ij(k) = E(k) / (4 pi k^4) (k^2 delta_ij - k_i k_j), for the normal
component Phi_33 = E(k) (k1^2 + k2^2) / (4 pi k^4), integrated over k3, gives the
two-sided two-dimensional wavenumber spectrum of w over the plane, a function of
kappa = |(k1, k2)| (rad/m) only, with int int Phi_ww dk1 dk2 = sigma_w^2:

    von Karman, E = (55/9) Gamma(5/6) / (sqrt(pi) Gamma(1/3)) sigma^2 l (l k)^4 / (1 + (l k)^2)^(17/6):
        Phi_ww(k1, k2) = (4 / (9 pi)) sigma^2 l^2 (l kappa)^2 / (1 + (l kappa)^2)^(7/3),   l = a L
    Dryden, E = (8/pi) sigma^2 L (L k)^4 / (1 + (L k)^2)^3:
        Phi_ww(k1, k2) = (3 / (4 pi)) sigma^2 L^2 (L kappa)^2 / (1 + (L kappa)^2)^(5/2)

(units (m/s)^2 / (rad/m)^2), with a = Gamma(1/3) / (sqrt(pi) Gamma(5/6)) = 1.33904
(:data:`jaxblade.turbulence.spectra.VON_KARMAN_A`, the specifications' 1.339). The
variance inside |k| < kappa has the closed forms (u = 1 + (l kappa)^2, l = L for Dryden)

    von Karman  F = 1 - (4/3) u^(-1/3) + (1/3) u^(-4/3);   Dryden  F = 1 - (3/2) u^(-1/2) + (1/2) u^(-3/2)

(:func:`radial_cdf`). Integrated over k2 the 2-D spectrum is the transverse 1-D (line)
spectrum of MIL-F-8785C (:func:`jaxblade.turbulence.spectra.von_karman`, component
"lateral"), which tests/turbulence/test_rotational.py checks. The correlation of w at
two points of the plane a distance s apart is the transverse correlation
(von Karman 1948; Hoblit 1988, Gust Loads on Aircraft, eqs. 2.15-2.16)

    von Karman  g(s) = sigma^2 (2^(2/3) / Gamma(1/3)) xi^(1/3) [K_(1/3)(xi) - (xi/2) K_(2/3)(xi)],  xi = s / (a L)
    Dryden      g(s) = sigma^2 (1 - s / (2 L)) exp(-s / L)

(:func:`transverse_correlation`; the Fourier pair of the spectra above fixes
xi = s / (1.339 L), the scale for which int_0^inf f ds = L).

Synthesis (:func:`field_grid`, :func:`sample_gusts`, :func:`body_fixed_gust`)
-----------------------------------------------------------------------------
A two-dimensional spectral representation (Shinozuka & Deodatis 1996, Appl. Mech.
Rev. 49(1), eq. 43, on a polar grid of the half plane 0 <= theta < pi):

    w(x) = sum_m sqrt(2 G_m) cos(k_m . x + Phi_m),   Phi_m ~ U(0, 2 pi) independent,

with G_m = 2 int_cell Phi_ww dk (m/s)^2, the exact cell variance (the radial shells'
closed-form F), so the field's variance is sum_m G_m = sigma^2 F(kappa_max) exactly.
The grid (:func:`wavenumber_shells`) is chosen from L and the largest separation
s_max (m) the user needs correct (the disk diameter, plus V tau for lags tau in forward
flight): shells fine in log(kappa) (ratio 1.08) below, then of width <= 0.5 / s_max,
up to kappa_res that holds all but ``resolve_tol`` of sigma^2; each with 2 n_theta >
kappa s_max + 6 (kappa s_max)^(1/3) + 10 angles, for which the angular (trapezoid)
sum equals the Bessel J_0 average to far below rounding at every s <= s_max; above
kappa_res, coarse shells (ratio 1.25, n_theta_tail angles) carry the rest up to
kappa_max (all but ``tail_tol``, or a given kappa_max: a time grid's Nyquist limit,
which :func:`sample_gusts` enforces). :func:`grid_correlation` gives the grid's own
correlation sum_m G_m cos(k_m . s), which :func:`grid_error` compares with g(s).
Phases of realization r come from
:func:`jaxblade.turbulence.synthesis.realization_phases` (key, r, STREAM_FIELD), so
a record is the same, bit for bit, in any batch, and the blade elements and the hub
of one realization sample one field.

Exact second-order statistics
-----------------------------
- :func:`gust_correlation`: R_ij(t, tau) = <w_i(t) w_j(t + tau)> = g(|X_j(t + tau) - X_i(t)|),
  (m/s)^2, periodic in t with period 2 pi / Omega_R (stationary in hover).
- Hover (V = 0): each element samples the same circle every revolution, so w_i(t) is
  periodic and its spectrum is lines at f_n = n Omega_R / (2 pi) (the frozen 2-D field
  has no other time scale). :func:`hover_lines` gives the line powers P_n^ij (one-sided,
  (m/s)^2: P_0 = c_0, P_n = 2 Re c_n), c_n the Fourier coefficients of the periodic
  R_ij(tau), by an FFT over one revolution. Equivalently c_n^ij = 2 pi int_0^inf
  Phi_ww(kappa) J_n(kappa r_i) J_n(kappa r_j) kappa dkappa (Jacobi-Anger below), which
  the tests use as the second method. Error: the FFT of M samples aliases c_(n + pM)
  into c_n; |c_n| ~ n^(-5/3) (the |tau|^(2/3) cusp of the von Karman R_ii at tau = 0),
  so the error is about 2 zeta(5/3) c_M; returned as the difference between M and M/2.
- Forward flight: :func:`averaged_spectrum` is the azimuth-averaged (time-averaged)
  one-sided spectrum G_ij(f) per Hz of the cyclostationary gusts: the cosine transform
  of R_bar_ij(tau) = (1/T) int_0^T R_ij(t, tau) dt (trapezoid in t over one
  revolution, exact to rounding for a smooth periodic integrand), by the trapezoid rule
  in tau on [0, tau_max] with tau_max where |g| has decayed below tol sigma^2. Its
  error: aliasing (Poisson summation) of G above 1 / dtau - f, relatively about
  2 (f dtau)^(5/3) (von Karman), removed to leading order by one Richardson step from a
  run at 2 dtau; the step's size is returned as the error estimate.

The exact method in forward flight: harmonics per element (:func:`element_harmonics`)
------------------------------------------------------------------------------------
For component m (wavenumber k_m = kappa_m (cos theta_m, sin theta_m)), Jacobi-Anger
gives exp(i k_m . X_j(t)) = sum_n i^n J_n(kappa_m r_j) exp(-i n (theta_m - psi0))
exp(i (n Omega_R - k1_m V) t), so

    w_j(t) = sum_m Re[ sqrt(2 G_m) exp(i Phi_m) u_mj(t) ],
    u_mj(t) = sum_{n=-N..N} H[m, n + N, j] exp(i (omega0_m + n Omega_R) t),
    omega0_m = -k1_m V (rad/s),  H[m, n, j] = i^n J_n(kappa_m r_j) exp(-i n (theta_m - psi0)).

The components are independent (independent phases), so for a linear periodic system
with steady complex response zeta_m(t) to the input vector (u_m1(t), ..., u_mNN(t)),
the response variance is sum_m G_m |zeta_m(t)|^2 (each u_m is exp(i omega0_m t) times
a 2 pi / Omega_R-periodic vector: one Floquet-harmonic solve per component). Truncation:
by Neumann's identity sum_n J_n(x)^2 = 1, the variance element j loses by keeping
|n| <= N is exactly sum_m G_m (1 - sum_{|n|<=N} J_n(kappa_m r_j)^2), returned as
``dropped``; :func:`harmonic_order` picks the N that keeps it below tol sigma^2. The
sum over m of the harmonic series equals the synthesized w_j(t) of the same grid and
phases to rounding (checked in the tests). The Monte Carlo takes its per-element
inputs from :func:`sample_gusts` (same grid, same phases).
"""

from __future__ import annotations

import math
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from ..checks import choice, concrete, integer, leaf, number, numbers, traced
from ..errors import InputError
from ..params import FIELD_SPECTRA, pytree_dataclass, static_field
from .spectra import VON_KARMAN_A, dryden, von_karman
from .synthesis import check_realizations, realization_phases

__all__ = [
    "STREAM_FIELD",
    "FieldGrid",
    "field_spectrum_2d",
    "radial_cdf",
    "transverse_correlation",
    "wavenumber_shells",
    "field_grid",
    "grid_for_rotor",
    "grid_correlation",
    "grid_error",
    "element_positions",
    "field_values",
    "sample_gusts",
    "body_fixed_gust",
    "gust_correlation",
    "hover_lines",
    "averaged_spectrum",
    "rotational_spectrum",
    "harmonic_order",
    "element_harmonics",
]

#: the phase stream of the rotor's gust field (0 and 1 are alpha_G and u_eta)
STREAM_FIELD = 2

_VK_C = 2.0 ** (2.0 / 3.0) / math.gamma(1.0 / 3.0)


def _norm(dx, dy):
    """sqrt(dx^2 + dy^2) with a zero (not NaN) gradient at zero separation."""
    d2 = dx**2 + dy**2
    pos = d2 > 0
    return jnp.where(pos, jnp.sqrt(jnp.where(pos, d2, 1.0)), 0.0)


def _check_field(sigma_w, length_scale, spectrum):
    choice("field_spectrum", spectrum, FIELD_SPECTRA)
    leaf("sigma_w", sigma_w, lo=0.0, allowed="an rms >= 0 (m/s)")
    leaf("length_scale", length_scale, lo=0.0, lo_open=True, allowed="an integral length scale > 0 (m)")


def _scale(length_scale, spectrum):
    """The spectra's length l: a L (von Karman), L (Dryden) (m)."""
    return (VON_KARMAN_A if spectrum == "von-karman" else 1.0) * length_scale


def field_spectrum_2d(k1, k2, sigma_w, length_scale, spectrum="von-karman"):
    """Phi_ww(k1, k2): the two-sided 2-D wavenumber spectrum of w over the disk plane,
    (m/s)^2 / (rad/m)^2, at k1, k2 (rad/m, broadcast); integrates to sigma_w^2 over the
    plane (module docstring: Batchelor's isotropic tensor integrated over k3).
    Differentiable in sigma_w and length_scale."""
    _check_field(sigma_w, length_scale, spectrum)
    l = _scale(length_scale, spectrum)
    x2 = l**2 * (jnp.asarray(k1, dtype=jnp.float64) ** 2 + jnp.asarray(k2, dtype=jnp.float64) ** 2)
    if spectrum == "von-karman":
        return (4.0 / (9.0 * jnp.pi)) * sigma_w**2 * l**2 * x2 * (1.0 + x2) ** (-7.0 / 3.0)
    return (3.0 / (4.0 * jnp.pi)) * sigma_w**2 * l**2 * x2 * (1.0 + x2) ** (-2.5)


def _cdf(kappa, l, spectrum):
    """F of the module docstring, l the spectra's length (m); NumPy or JAX arrays."""
    u = 1.0 + (l * kappa) ** 2
    if spectrum == "von-karman":
        return 1.0 - (4.0 / 3.0) * u ** (-1.0 / 3.0) + (1.0 / 3.0) * u ** (-4.0 / 3.0)
    return 1.0 - 1.5 * u**-0.5 + 0.5 * u**-1.5


def radial_cdf(kappa, length_scale, spectrum="von-karman"):
    """F(kappa): the fraction of sigma_w^2 at wavenumbers |k| < kappa (rad/m), closed form
    (module docstring); 0 at 0, 1 at infinity. JAX (differentiable in length_scale)."""
    return _cdf(jnp.asarray(kappa, dtype=jnp.float64), _scale(length_scale, spectrum), spectrum)


# K_nu(x) = int_0^inf exp(-x cosh t) cosh(nu t) dt: the trapezoid rule on [0, 32], h = 0.2,
# converges geometrically (the integrand is analytic in the strip |Im t| < pi/2); for
# x >= 1e-12 the integrand is below exp(-36) at t = 32. Relative error < 1e-14 for
# x <= 5 and absolute error below 1e-14 everywhere (for large x the integrand narrows to
# width 1/sqrt(x), but K_nu(x) < 1e-13 there); tests compare scipy.special.kv.
_KT = np.arange(0.0, 32.0 + 1e-9, 0.2)
_KW = np.full(_KT.shape, 0.2)
_KW[0] = 0.1


_KC13 = _KW * np.cosh(_KT / 3.0)
_KC23 = _KW * np.cosh(2.0 * _KT / 3.0)


def _xk(x, nu, p):
    """x^p K_nu(x) for x > 0 (JAX, differentiable); x of any shape."""
    e = jnp.exp(-jnp.asarray(x)[..., None] * jnp.cosh(jnp.asarray(_KT)))
    return x**p * jnp.sum(jnp.asarray(_KW * np.cosh(nu * _KT)) * e, axis=-1)


def _vk_g(xi):
    """(2^(2/3) / Gamma(1/3)) xi^(1/3) [K_1/3(xi) - (xi/2) K_2/3(xi)] for xi >= 1e-12, one exp per node."""
    e = jnp.exp(-xi[..., None] * jnp.asarray(np.cosh(_KT)))
    k13 = jnp.sum(jnp.asarray(_KC13) * e, axis=-1)
    k23 = jnp.sum(jnp.asarray(_KC23) * e, axis=-1)
    return _VK_C * xi ** (1.0 / 3.0) * (k13 - 0.5 * xi * k23)


def transverse_correlation(s, sigma_w, length_scale, spectrum="von-karman"):
    """g(s) = <w(p) w(p + s)> for in-plane separations s (m, any shape, >= 0), (m/s)^2:
    the closed forms of the module docstring (von Karman: Bessel K with xi = s / (a L),
    a = 1.33904; Dryden: (1 - s/2L) exp(-s/L)). g(0) = sigma_w^2. JAX,
    differentiable in s, sigma_w and length_scale (g'(0) is infinite for von Karman:
    the derivative in s at s = 0 is not defined)."""
    _check_field(sigma_w, length_scale, spectrum)
    s = jnp.abs(jnp.asarray(s, dtype=jnp.float64))
    if spectrum == "dryden":
        q = s / length_scale
        return sigma_w**2 * (1.0 - 0.5 * q) * jnp.exp(-q)
    xi = s / (VON_KARMAN_A * length_scale)
    small = xi < 1e-12
    x = jnp.where(small, 1.0, xi)  # a safe value where the limit 1 is taken
    val = _vk_g(x)
    return sigma_w**2 * jnp.where(small, 1.0, val)


# --- the synthesis grid -----------------------------------------------------------------


@pytree_dataclass
class FieldGrid:
    """The components of the 2-D spectral representation (flattened, n components).

    k1, k2: wavenumbers (rad/m), kappa = |k|, theta in [0, pi) (rad): static grid
    arrays (leaves that are not traced in practice); weight: G_m (m/s)^2, the variance
    each component carries (a traced leaf: gradients in sigma_w and L flow through
    it). Static: spectrum, kappa_max (rad/m), max_separation (m, the separation up
    to which the grid was built to be correct), n (number of components).
    """

    k1: jnp.ndarray
    k2: jnp.ndarray
    kappa: jnp.ndarray
    theta: jnp.ndarray
    weight: jnp.ndarray
    spectrum: str = static_field("von-karman")
    kappa_max: float = static_field(0.0)
    max_separation: float = static_field(0.0)
    n: int = static_field(0)

    def variance(self):
        """sum_m G_m: the synthesized field's exact variance, (m/s)^2."""
        return jnp.sum(self.weight)


def _kappa_at(frac_left, l, spectrum):
    """kappa (rad/m) at which 1 - F = frac_left (bisection on log kappa, host side)."""
    lo, hi = -12.0, 12.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if 1.0 - _cdf(10.0**mid / l, l, spectrum) > frac_left:
            lo = mid
        else:
            hi = mid
    return 10.0**hi / l


def _n_theta(kappa_s, s_max):
    x = kappa_s * s_max
    return max(8, int(math.ceil(0.5 * (x + 6.0 * x ** (1.0 / 3.0) + 10.0))))


def wavenumber_shells(length_scale: float, max_separation: float, spectrum: str = "von-karman", *,
                      resolve_tol: float = 0.05, tail_tol: float = 0.005, n_theta_tail: int = 12,
                      kappa_max: float | None = None):
    """The polar grid (host side, NumPy): shell edges (rad/m), the shells' wavenumbers
    (their midpoints) and each shell's number of angles on [0, pi).

    length_scale: L (m, concrete); max_separation: s_max (m), the largest in-plane
    separation whose correlation the grid resolves; resolve_tol: the fraction of
    sigma^2 above kappa_res (the resolved part's end); tail_tol: the fraction left
    out above kappa_max; kappa_max (rad/m): given, it replaces the one from tail_tol (a
    time grid's Nyquist limit: kappa_max = pi / (dt (Omega_R r_max + V))), and the
    variance above it is left out (FieldGrid.variance() says how much is kept).
    Returns dict(edges, kappa, n_theta, kappa_res, kappa_max).
    """
    choice("field_spectrum", spectrum, FIELD_SPECTRA)
    L = number("length_scale", length_scale, lo=0.0, lo_open=True, allowed="a length scale > 0 (m)")
    s_max = number("max_separation", max_separation, lo=0.0, lo_open=True, allowed="a separation > 0 (m)")
    rt = number("resolve_tol", resolve_tol, lo=1e-6, hi=0.5, allowed="a fraction in [1e-6, 0.5]")
    tt = number("tail_tol", tail_tol, lo=1e-8, hi=rt, allowed=f"a fraction in [1e-8, resolve_tol = {rt}]")
    integer("n_theta_tail", n_theta_tail, lo=2, hi=10000)
    l = _scale(L, spectrum)
    k_res = _kappa_at(rt, l, spectrum)
    k_max = _kappa_at(tt, l, spectrum)
    if kappa_max is not None:
        k_max = number("kappa_max", kappa_max, lo=0.0, lo_open=True, allowed="a wavenumber > 0 (rad/m)")
        k_res = min(k_res, k_max)
    du = 0.5 / s_max
    edges = [0.0, 0.01 / l]
    if edges[-1] >= k_res:
        edges = [0.0, k_res]
    while edges[-1] < k_res:
        edges.append(min(edges[-1] + min(0.08 * edges[-1], du), k_res))
    n_res = len(edges) - 1
    while edges[-1] < k_max:
        edges.append(min(edges[-1] * 1.25, k_max))
    e = np.asarray(edges)
    kap = 0.5 * (e[1:] + e[:-1])
    nth = np.array([_n_theta(k, s_max) if i < n_res else min(n_theta_tail, _n_theta(k, s_max))
                    for i, k in enumerate(kap)])
    return dict(edges=e, kappa=kap, n_theta=nth, kappa_res=float(k_res), kappa_max=float(e[-1]))


def field_grid(sigma_w, length_scale, spectrum="von-karman", *, max_separation, shells=None, **shell_kw):
    """The :class:`FieldGrid` of the field (sigma_w m/s, length_scale L m) resolving
    separations up to max_separation (m). The geometry comes from
    :func:`wavenumber_shells` (built from the concrete L, or pass ``shells`` when L is
    traced); the weights G_m = (F(b) - F(a)) sigma^2 / n_theta of each shell [a, b]
    are JAX functions of sigma_w and L (differentiable with the grid held fixed)."""
    _check_field(sigma_w, length_scale, spectrum)
    if shells is None:
        if traced(length_scale):
            raise InputError("shells", None, "wavenumber_shells(...) of a concrete L when length_scale is traced")
        shells = wavenumber_shells(float(concrete(length_scale)), max_separation, spectrum, **shell_kw)
    e, kap, nth = shells["edges"], shells["kappa"], shells["n_theta"]
    shell = np.repeat(np.arange(kap.size), nth)
    j = np.concatenate([np.arange(n) for n in nth])
    theta = (j + 0.5) * np.pi / nth[shell]
    kk = kap[shell]
    cdf = radial_cdf(jnp.asarray(e), length_scale, spectrum)
    w_shell = sigma_w**2 * (cdf[1:] - cdf[:-1])
    weight = (w_shell / jnp.asarray(nth, dtype=jnp.float64))[shell]
    return FieldGrid(k1=jnp.asarray(kk * np.cos(theta)), k2=jnp.asarray(kk * np.sin(theta)), kappa=jnp.asarray(kk),
                     theta=jnp.asarray(theta), weight=weight, spectrum=spectrum,
                     kappa_max=float(shells["kappa_max"]), max_separation=float(max_separation), n=int(kk.size))


def grid_for_rotor(rotor, tip_radius, dt=None, *, max_separation=None, **shell_kw):
    """The :class:`FieldGrid` of a :class:`jaxblade.params.Rotor`'s field (sigma_w,
    length_scale, field_spectrum) for blades up to tip_radius (m): max_separation (m)
    defaults to the disk's diameter 2 tip_radius; with dt (s, a record's step) kappa_max
    is capped at the Nyquist limit pi / (dt (Omega_R tip_radius + V)), V = advance_ratio
    Omega_R tip_radius, so that :func:`sample_gusts` accepts the record (the variance
    left out above it: sigma_w^2 - grid.variance()). shell_kw: :func:`wavenumber_shells`'s."""
    R_tip = number("tip_radius", tip_radius, lo=0.0, lo_open=True, allowed="a tip radius > 0 (m)")
    om = float(rotor.speed)
    V = float(rotor.forward_speed(R_tip))
    kw = dict(shell_kw)
    if dt is not None:
        step = number("dt", dt, lo=0.0, lo_open=True, allowed="a time step > 0 (s)")
        k_nyq = math.pi / (step * (om * R_tip + V)) if om * R_tip + V > 0 else math.inf
        l = _scale(float(rotor.length_scale), rotor.field_spectrum)
        k_tail = _kappa_at(kw.get("tail_tol", 0.005), l, rotor.field_spectrum)
        if k_nyq < k_tail:
            kw["kappa_max"] = min(k_nyq, kw.get("kappa_max", math.inf))
    s_max = 2.0 * R_tip if max_separation is None else max_separation
    return field_grid(rotor.sigma_w, rotor.length_scale, rotor.field_spectrum, max_separation=s_max, **kw)


def grid_correlation(grid: FieldGrid, sx, sy):
    """The grid's own correlation sum_m G_m cos(k_m . s) at separations (sx, sy) (m,
    broadcast), (m/s)^2: the exact ensemble correlation of the synthesized field."""
    arg = grid.k1 * jnp.asarray(sx)[..., None] + grid.k2 * jnp.asarray(sy)[..., None]
    return jnp.sum(grid.weight * jnp.cos(arg), axis=-1)


def grid_error(grid: FieldGrid, sigma_w, length_scale, n_s: int = 64, directions=(0.0, 0.3, 0.9, 1.4)):
    """max |grid_correlation - g| / sigma^2 over s in [0, max_separation] in a few
    directions (rad): the grid's check (host side; a float)."""
    s = np.linspace(0.0, grid.max_separation, n_s)
    g = np.asarray(transverse_correlation(s, sigma_w, length_scale, grid.spectrum))
    err = 0.0
    for a in directions:
        c = np.asarray(grid_correlation(grid, s * math.cos(a), s * math.sin(a)))
        err = max(err, float(np.max(np.abs(c - g))))
    return err / float(sigma_w) ** 2


# --- sampling -----------------------------------------------------------------------------


def element_positions(radii, t, omega, speed, psi0=0.0):
    """The air-frame positions X(t) = (r cos psi - V t, r sin psi), psi = Omega t + psi0,
    of elements at radii r (m, shape (NN,)) at times t (s, shape (n_t,)): returns
    (x, y), each (n_t, NN), in m. omega: Omega_R (rad/s); speed: V (m/s)."""
    t = jnp.asarray(t, dtype=jnp.float64)[:, None]
    r = jnp.asarray(radii, dtype=jnp.float64)[None, :]
    psi = omega * t + psi0
    return r * jnp.cos(psi) - speed * t, r * jnp.sin(psi) + 0.0 * t


def field_values(grid: FieldGrid, phases, x, y):
    """w = sum_m sqrt(2 G_m) cos(k1_m x + k2_m y + Phi_m) at points (x, y) (m, same
    shape), m/s. phases: (grid.n,) rad."""
    amp = jnp.sqrt(2.0 * grid.weight)
    arg = grid.k1 * x[..., None] + grid.k2 * y[..., None] + phases
    return jnp.sum(amp * jnp.cos(arg), axis=-1)


def _check_sampling(grid, radii, t, omega, speed, nyquist=True):
    r = numbers("radii", radii, lo=0.0, allowed="radii >= 0 (m)")
    if r.ndim != 1 or r.size < 1:
        raise InputError("radii", f"shape {r.shape}", "a 1-D array of element radii (m)")
    tt = numbers("t", t, allowed="finite times (s)")
    if tt.ndim != 1 or tt.size < 1:
        raise InputError("t", f"shape {tt.shape}", "a 1-D array of times (s)")
    leaf("omega", omega, lo=0.0, allowed="a rotation speed >= 0 (rad/s)")
    leaf("speed", speed, lo=0.0, allowed="a forward speed >= 0 (m/s)")
    if nyquist and tt.size > 1 and not traced((omega, speed)):
        dt = float(np.min(np.diff(tt)))
        # the fastest element meets kappa_max at (Omega r + V) kappa_max / (2 pi) Hz
        f_top = (float(omega) * float(np.max(r)) + float(speed)) * grid.kappa_max / (2 * math.pi)
        if dt <= 0 or f_top > 0.5 / dt * (1 + 1e-12):
            raise InputError("t", f"steps of {dt:g} s",
                             f"increasing times with dt <= 1/(2 f_top) = {0.5 / f_top:g} s: the grid's highest "
                             f"wavenumber {grid.kappa_max:g} rad/m passes the fastest element at {f_top:g} Hz "
                             "(or build the grid with kappa_max <= pi / (dt (Omega_R r_max + V)))")
    return r, tt


def _batch(grid, n_el):
    return max(1, int(4_000_000 // max(1, grid.n * n_el)))


@partial(jax.jit, static_argnames=("batch",))
def _sample(key, rs, grid, radii, t, omega, speed, psi0, batch):
    x, y = element_positions(radii, t, omega, speed, psi0)  # (n_t, NN)

    def one(r):
        ph = realization_phases(key, r, grid.n, STREAM_FIELD)
        return jax.lax.map(lambda xy: field_values(grid, ph, xy[0], xy[1]), (x, y), batch_size=batch)

    return jax.lax.map(one, rs)


def sample_gusts(key, realizations, grid: FieldGrid, radii, t, omega, speed, psi0=0.0, *, nyquist=True):
    """The rotationally sampled gusts w_j(t) (m/s) of elements at radii (m, (NN,)) over
    the times t (s, (n_t,)): shape (n_real, n_t, NN). The Monte Carlo's per-element input.

    key: a jax.random key; realizations: indices r (phases from
    realization_phases(key, r, grid.n, STREAM_FIELD): batch-independent); grid: a
    :class:`FieldGrid`; omega: Omega_R (rad/s); speed: V (m/s); psi0: the blade's
    azimuth at t = 0 (rad). Differentiable in the grid's weights, omega, speed.
    Checked first: the shapes and (unless nyquist=False: times that are not a record's
    grid, e.g. pairs t, t + tau for correlations) the smallest step dt against the
    grid's highest wavenumber, 1/(2 dt) >= (Omega_R r_max + V) kappa_max / (2 pi)."""
    rs = check_realizations(realizations)
    r, tt = _check_sampling(grid, radii, t, omega, speed, nyquist)
    return _sample(key, rs, grid, jnp.asarray(r), jnp.asarray(tt), omega, speed, psi0, _batch(grid, r.size))


def body_fixed_gust(key, realizations, grid: FieldGrid, t, speed, *, nyquist=True):
    """The body-fixed gust w_G(t) = w(-V t, 0) (m/s) at the hub of the same field (the
    same realizations' phases as :func:`sample_gusts`): shape (n_real, n_t)."""
    return sample_gusts(key, realizations, grid, np.zeros(1), t, 0.0, speed, nyquist=nyquist)[..., 0]


# --- exact second-order statistics --------------------------------------------------------


def gust_correlation(radii, t, tau, omega, speed, sigma_w, length_scale, spectrum="von-karman", psi0=0.0):
    """R_ij(t, tau) = <w_i(t) w_j(t + tau)> = g(|X_j(t + tau) - X_i(t)|), (m/s)^2.

    radii (NN,) m; t, tau (s) broadcast against each other (shape B); returns B + (NN, NN).
    Periodic in t with period 2 pi / omega; in hover (speed 0) independent of t. JAX,
    differentiable in every argument (except at zero separation for von Karman)."""
    _check_field(sigma_w, length_scale, spectrum)
    t, tau = jnp.broadcast_arrays(jnp.asarray(t, dtype=jnp.float64), jnp.asarray(tau, dtype=jnp.float64))
    r = jnp.asarray(radii, dtype=jnp.float64)
    p0 = omega * t + psi0
    p1 = p0 + omega * tau
    c0, s0 = jnp.cos(p0)[..., None, None], jnp.sin(p0)[..., None, None]
    c1, s1 = jnp.cos(p1)[..., None, None], jnp.sin(p1)[..., None, None]
    dx = r[None, :] * c1 - r[:, None] * c0 - speed * tau[..., None, None]
    dy = r[None, :] * s1 - r[:, None] * s0
    return transverse_correlation(_norm(dx, dy), sigma_w, length_scale, spectrum)


def hover_lines(radii, omega, sigma_w, length_scale, spectrum="von-karman", *, n_max=20, n_fft=2**14):
    """The hover (V = 0) line spectrum of the rotationally sampled gusts: the frozen
    field makes w_i(t) periodic in 2 pi / Omega_R, so the spectrum is lines at
    f_n = n Omega_R / (2 pi) (Hz), n = 0..n_max.

    Returns dict(f_hz (n_max + 1,), power (n_max + 1, NN, NN) one-sided line powers
    ((m/s)^2: P_0 = c_0, P_n = 2 Re c_n; the sum over all n of P_n^ii is sigma^2), error (the largest
    |P(n_fft) - P(n_fft / 2)|, (m/s)^2)). c_n: the FFT of R_ij(tau) over one revolution."""
    number("omega", omega, lo=0.0, lo_open=True, allowed="a rotation speed > 0 (rad/s)")
    integer("n_max", n_max, lo=0, hi=n_fft // 4)
    integer("n_fft", n_fft, lo=16)

    def lines(m):
        tau = jnp.arange(m) * (2.0 * jnp.pi / omega / m)
        R = gust_correlation(radii, 0.0, tau, omega, 0.0, sigma_w, length_scale, spectrum)  # (m, NN, NN)
        c = jnp.fft.fft(R, axis=0)[: n_max + 1] / m
        p = jnp.real(c) * jnp.where(jnp.arange(n_max + 1) == 0, 1.0, 2.0)[:, None, None]
        return p

    p = lines(n_fft)
    err = jnp.max(jnp.abs(p - lines(n_fft // 2)))
    return dict(f_hz=np.arange(n_max + 1) * omega / (2 * np.pi), power=p, error=err)


def averaged_spectrum(radius, f_hz, omega, speed, sigma_w, length_scale, spectrum="von-karman", *,
                      dtau=None, decay_tol=1e-6, n_azimuth=64, radius_j=None):
    """The azimuth-averaged one-sided cross-spectrum G_ij(f) ((m/s)^2/Hz) of the gusts at
    radius (m, element i) and radius_j (m, element j; default the same element) in
    forward flight (speed V > 0), at frequencies f_hz (Hz, any shape): for i = j the
    cosine transform 4 int_0^inf R_bar(tau) cos(2 pi f tau) dtau of the time-averaged
    correlation (real); for i != j the complex G_ij = 2 int R_bar_ij(tau) e^(-2 pi i f tau)
    dtau over all tau, with R_bar_ij(-tau) = R_bar_ji(tau).

    omega: Omega_R (rad/s, may be 0: the body-fixed limit at the station); dtau (s):
    default 1 / (40 f_top) with f_top the larger of max(f_hz) and Omega_R / 2 pi;
    tau_max = (2 r_max + s_decay) / V with |g(s)| < decay_tol sigma^2 beyond s_decay.
    The trapezoid rules in tau (dtau and 2 dtau) and in azimuth (n_azimuth and half),
    with one Richardson step in each for the error's order (h^(5/3) von Karman, h^2
    Dryden: the cusp of g at zero separation, met at tau = 0 and, in azimuth, where the
    element's path through the air crosses itself). Returns dict(g=G (f's shape),
    error (f's shape, (m/s)^2/Hz: the sizes of the two Richardson steps, an estimate of
    the error left), dtau, tau_max).
    Host-driven sizes, JAX arithmetic (differentiable in sigma_w, omega, speed)."""
    _check_field(sigma_w, length_scale, spectrum)
    V = number("speed", speed, lo=0.0, lo_open=True, allowed="a forward speed > 0 (m/s) (hover: hover_lines)")
    Om = number("omega", omega, lo=0.0, allowed="a rotation speed >= 0 (rad/s)")
    ri = number("radius", radius, lo=0.0, allowed="a radius >= 0 (m)")
    rj = ri if radius_j is None else number("radius_j", radius_j, lo=0.0, allowed="a radius >= 0 (m)")
    f = np.asarray(numbers("f_hz", f_hz, lo=0.0, allowed="frequencies >= 0 (Hz)"))
    L = float(length_scale)
    s = np.linspace(0.0, 200.0 * L, 20001)
    gs = np.abs(np.asarray(transverse_correlation(s, 1.0, L, spectrum)))
    s_decay = float(s[np.nonzero(gs > decay_tol)[0][-1] + 1]) if np.any(gs > decay_tol) else 0.0
    tau_max = (2.0 * max(ri, rj) + s_decay) / V
    f_top = max(float(np.max(f)) if f.size else 0.0, Om / (2 * np.pi), 1e-9)
    dtau = 1.0 / (40.0 * f_top) if dtau is None else number("dtau", dtau, lo=0.0, lo_open=True)
    n_az = integer("n_azimuth", n_azimuth, lo=2)
    n_az += n_az % 2
    t_az = jnp.arange(n_az) * (2 * jnp.pi / Om / n_az) if Om > 0 else jnp.zeros(2)
    fj = jnp.asarray(f.ravel())
    n = int(math.ceil(tau_max / dtau)) + 1
    n += (n + 1) % 2  # odd: the 2 dtau rule uses every other sample
    chunk = max(1, 20_000 // n_az)
    n_pad = -(-n // chunk) * chunk
    tau = jnp.arange(n_pad) * dtau

    def rbar(a, b, tc):  # azimuth means (all, every other) of <w_a(t) w_b(t + tau)>, tau (chunk,)
        p0 = Om * t_az[:, None]
        p1 = p0 + Om * tc[None, :]
        dx = b * jnp.cos(p1) - a * jnp.cos(p0) - V * tc[None, :]
        dy = b * jnp.sin(p1) - a * jnp.sin(p0)
        R = transverse_correlation(_norm(dx, dy), sigma_w, L, spectrum)
        return jnp.stack([jnp.mean(R, axis=0), jnp.mean(R[::2], axis=0)])

    def means(a, b):
        out = jax.lax.map(partial(rbar, a, b), tau.reshape(-1, chunk))  # (n_chunks, 2, chunk)
        return jnp.transpose(out, (1, 0, 2)).reshape(2, -1)[:, :n]

    cross = rj != ri
    r_ij = means(ri, rj)
    r_ji = means(rj, ri) if cross else None

    def transform(k, az):  # the trapezoid rule with step k dtau on the az-th azimuth mean
        tk, w = tau[:n:k], jnp.full((n - 1) // k + 1, k * dtau).at[0].set(0.5 * k * dtau)
        out = []
        for fc in jnp.array_split(fj, max(1, fj.size * tk.size // 4_000_000 + 1)):
            arg = 2 * jnp.pi * fc[:, None] * tk[None, :]
            if not cross:  # R_bar_ii is even in tau: the cosine transform
                out.append(4.0 * jnp.sum((w * r_ij[az, ::k])[None, :] * jnp.cos(arg), axis=1))
            else:  # G_ij = 2 int_-inf^inf R_bar_ij(tau) e^(-i w tau) dtau, R_bar_ij(-tau) = R_bar_ji(tau)
                out.append(2.0 * jnp.sum(w[None, :] * (r_ij[az, ::k][None, :] * jnp.exp(-1j * arg)
                                                       + r_ji[az, ::k][None, :] * jnp.exp(1j * arg)), axis=1))
        return jnp.concatenate(out)

    # both trapezoid rules (in tau, and in azimuth where the element's path through the air
    # crosses itself) err as h^p, p = 5/3 for von Karman (the s^(2/3) cusp of g at s = 0) or
    # 2 for Dryden (|s|): one Richardson step in each, from 2 dtau and from half the azimuths
    g1 = transform(1, 0)
    q = 2.0 ** (5.0 / 3.0 if spectrum == "von-karman" else 2.0) - 1.0
    c_tau = (g1 - transform(2, 0)) / q
    c_az = (g1 - transform(1, 1)) / q if Om > 0 else 0.0 * g1
    g = g1 + c_tau + c_az
    err = jnp.abs(c_tau) + jnp.abs(c_az)
    return dict(g=g.reshape(f.shape), error=err.reshape(f.shape), dtau=dtau, tau_max=tau_max)


def rotational_spectrum(rotor, radius, f_hz, *, tip_radius):
    """The rotationally sampled spectrum at one blade station of a
    :class:`jaxblade.params.Rotor` (its speed, advance_ratio, sigma_w, length_scale,
    field_spectrum): V = advance_ratio Omega_R tip_radius (m/s).

    Forward flight (V > 0): dict(kind="continuous", f_hz, g ((m/s)^2/Hz, azimuth
    averaged), body_fixed (the hub's w_G spectrum at V, MIL-F-8785C transverse form),
    error); hover: dict(kind="lines", f_hz (n Omega_R / 2 pi), power ((m/s)^2), error)."""
    Om = float(rotor.speed)
    V = float(rotor.forward_speed(float(tip_radius)))
    sw, L, sp = float(rotor.sigma_w), float(rotor.length_scale), rotor.field_spectrum
    if V > 0:
        out = averaged_spectrum(radius, f_hz, Om, V, sw, L, sp)
        fn = von_karman if sp == "von-karman" else dryden
        body = fn(np.maximum(np.asarray(f_hz, dtype=float), 1e-12), sw, L, V, "lateral") if sw > 0 else 0.0 * out["g"]
        return dict(kind="continuous", f_hz=np.asarray(f_hz), g=out["g"], body_fixed=body, error=out["error"])
    f = np.asarray(f_hz, dtype=float)
    n_max = int(np.floor(np.max(f) * 2 * np.pi / Om)) if f.size else 0
    h = hover_lines(np.array([float(radius)]), Om, sw, L, sp, n_max=max(n_max, 1))
    return dict(kind="lines", f_hz=h["f_hz"], power=h["power"][:, 0, 0], error=h["error"])


# --- harmonics for the exact periodic method ----------------------------------------------


#: the Bessel orders :func:`harmonic_order` tabulates first (doubled until N fits)
FIRST_ORDERS = 16


def _bessel_table(nmax, x, nmin=0):
    """J_n(x) for n = nmin..nmax (scipy, host side): shape (nmax + 1 - nmin,) + x.shape."""
    from scipy.special import jv

    return jv(np.arange(nmin, nmax + 1).reshape((-1,) + (1,) * np.ndim(x)), x)


def _dropped(grid, radii, n_max, table=None):
    """(each component's and element's dropped fraction, J_0..J_n_max); ``table``: a
    table of more orders at the same arguments, whose first n_max + 1 rows are the
    same J (J_n is elementwise), so that a search computes one table."""
    if table is None:
        x = np.asarray(grid.kappa)[:, None] * np.asarray(radii)[None, :]  # (n, NN)
        table = _bessel_table(n_max, x)
    J = table[:n_max + 1]
    kept = J[0] ** 2 + 2.0 * np.sum(J[1:] ** 2, axis=0)
    return np.clip(1.0 - kept, 0.0, None), J


def harmonic_order(grid: FieldGrid, radii, tol=1e-3, n_limit=400):
    """The smallest N with every element's dropped variance sum_m G_m (1 - sum_{|n|<=N}
    J_n^2(kappa_m r_j)) <= tol * (the grid's variance), host side (an int)."""
    r = numbers("radii", radii, lo=0.0, allowed="radii >= 0 (m)")
    number("tol", tol, lo=0.0, lo_open=True, hi=1.0)
    G = np.asarray(grid.weight)
    x = np.asarray(grid.kappa)[:, None] * r[None, :]

    def fits(n, table):
        return np.max(G @ _dropped(grid, r, n, table)[0]) <= tol * G.sum()

    # the dropped variance falls as N grows: the table's orders doubled until N fits
    # (each time only the new ones), then bisected in it. J_n is elementwise, so this is
    # the N of one table of n_limit orders, which took seconds where N is a few tens
    lo, hi = 0, min(FIRST_ORDERS, int(n_limit))
    table = _bessel_table(hi, x)
    while not fits(hi, table):
        if hi >= n_limit:
            raise InputError("tol", tol, f"a tolerance reachable with N <= n_limit = {n_limit} harmonics")
        lo, hi = hi + 1, min(2 * hi, int(n_limit))
        table = np.concatenate([table, _bessel_table(hi, x, lo)])
    while lo < hi:
        mid = (lo + hi) // 2
        if fits(mid, table):
            hi = mid
        else:
            lo = mid + 1
    return lo


def element_harmonics(grid: FieldGrid, radii, omega, speed, n_harmonics: int, psi0=0.0):
    """The exact forward-flight input of each element as harmonics of each component
    (module docstring, "The exact method in forward flight").

    grid: a :class:`FieldGrid` (n components); radii (NN,) m; omega Omega_R (rad/s);
    speed V (m/s); n_harmonics: N (harmonics n = -N..N; :func:`harmonic_order`);
    psi0: the blade's azimuth at t = 0 (rad). Returns dict(
      weight (n,) G_m (m/s)^2 (traced: differentiable in sigma_w, L),
      omega0 (n,) = -k1_m V (rad/s),
      n (2N + 1,) the harmonic numbers, omega_n = omega0_m + n Omega_R (rad/s) the frequencies,
      H (n, 2N + 1, NN) complex: u_mj(t) = sum_n H[m, n, j] exp(i (omega0_m + n Omega_R) t),
      dH_dr (n, 2N + 1, NN) complex (1/m): its derivative in the element's radius r_j,
      dropped (NN,) (m/s)^2: the variance each element loses by the truncation).
    w_j(t) = sum_m Re[sqrt(2 G_m) exp(i Phi_m) u_mj(t)] with the phases of
    :func:`sample_gusts`; variance of a linear response: sum_m G_m |zeta_m(t)|^2.
    A radius 0 gives the hub's body-fixed gust (H = 1 at n = 0 only)."""
    r = numbers("radii", radii, lo=0.0, allowed="radii >= 0 (m)")
    N = integer("n_harmonics", n_harmonics, lo=0, hi=2000)
    J1 = _bessel_table(N + 1, np.asarray(grid.kappa)[:, None] * r[None, :])
    drop, J = _dropped(grid, r, N, J1)  # J: (N + 1, n, NN)
    kap = np.asarray(grid.kappa)[None, :, None]
    # d/dr J_n(kappa r) = kappa (J_{n-1} - J_{n+1}) / 2, and -kappa J_1 for n = 0
    dJ = np.concatenate([-kap * J1[1:2], 0.5 * kap * (J1[0:N] - J1[2:N + 2])], axis=0)
    n = np.arange(-N, N + 1)
    sign = ((-1.0) ** np.abs(n[:N]))[:, None, None]  # J_-n = (-1)^n J_n
    Jn = np.concatenate([sign * J[:0:-1], J], axis=0)
    dJn = np.concatenate([sign * dJ[:0:-1], dJ], axis=0)
    th = np.asarray(grid.theta)
    phase = (1j ** (n % 4))[None, :] * np.exp(-1j * n[None, :] * (th[:, None] - psi0))  # (n_comp, 2N+1)
    H = phase[:, :, None] * np.transpose(Jn, (1, 0, 2))
    dH = phase[:, :, None] * np.transpose(dJn, (1, 0, 2))
    om = jnp.asarray(omega, dtype=jnp.float64)
    omega0 = -grid.k1 * speed
    return dict(weight=grid.weight, omega0=omega0, n=n, omega_n=omega0[:, None] + n[None, :] * om,
                H=jnp.asarray(H), dH_dr=jnp.asarray(dH), dropped=jnp.asarray(np.asarray(grid.weight) @ drop))

"""Theodorsen's and Sears' functions, and the indicial functions of Wagner and Kussner.

``theodorsen(k)`` and ``sears(k)`` take the reduced frequency k = omega b / u0 (-, real,
> 0, any array shape) and return complex arrays of the same shape. They are jit- and
vmap-able and differentiable in k (forward and reverse, any order).

How the Bessel functions are evaluated: JAX has no Y0/Y1, so J0, J1, Y0, Y1 are
written here in pure jnp (:func:`bessel01`: power series, Miller's recurrence with
Neumann's series, Hankel's asymptotic expansion; ~1e-14 relative to |H_n|, so C(k)
and S(k) agree with SciPy to ~1e-13 on [1e-3, 1e4]). No host callback: they run on
an accelerator inside jit. Derivatives come from the Bessel identities
d/dk H0 = -H1, d/dk H1 = H0 - H1/k in a ``custom_jvp`` (exact, any order), not from
differentiating the branches.

Wagner and Kussner (docs/model.md section 7, Fig. 6): R.T. Jones' and Sears-Sparks'
exponential approximations (jnp) and the exact indicial functions from the Fourier
integral (2/pi) int_0^inf Re(H(k)) sin(k s)/k dk with H = C (Wagner) or H = S e^(-ik),
Sears' function referred to the leading edge (Kussner) (NumPy/SciPy, host-side; for
tests and plots).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from ..checks import numbers

__all__ = [
    "bessel01",
    "hankel2_01",
    "theodorsen",
    "sears",
    "lag_function",
    "apply_transfer",
    "wagner_jones",
    "kussner_sears_sparks",
    "wagner_exact",
    "kussner_exact",
    "WAGNER_JONES",
    "KUSSNER_SEARS_SPARKS",
]

#: R.T. Jones' Wagner approximation 1 - A1 e^(-b1 s) - A2 e^(-b2 s): ((A1, b1), (A2, b2)).
WAGNER_JONES = ((0.165, 0.0455), (0.335, 0.3))
#: Sears-Sparks' Kussner approximation 1 - 0.5 e^(-0.13 s) - 0.5 e^(-s).
KUSSNER_SEARS_SPARKS = ((0.5, 0.13), (0.5, 1.0))

# k is clamped here from below: Y1 ~ -2/(pi k) would overflow near 1e-308, and
# C(1e-300) is 1 to machine precision anyway.
_K_TINY = 1e-300


def _check_k(k, name="k"):
    """Refuse concrete k <= 0 or non-finite k before anything is traced (a tracer passes)."""
    numbers(name, k, lo=0.0, lo_open=True, allowed="a finite reduced frequency > 0")


# --- J0, J1, Y0, Y1 for real x > 0 in pure jnp ------------------------------------------
# Three branches, each accurate to ~1e-14 relative to |H_n(x)| (tested against SciPy on
# [1e-200, 1e4]): the power series for x <= 4 (cancellation there costs at most
# I0(4) ~ 11 ulps); Miller's backward recurrence for J_n from n = 80 with Neumann's
# series for Y0, Y1 on (4, 30] (the recurrence grows by < 1e100 there: no overflow);
# Hankel's asymptotic expansion for x > 30 (its smallest term, ~ e^(-2x), is below
# 1e-26 there). Each branch sees its input clamped into its own range, so the unused
# ones never overflow.
_EULER = 0.57721566490153286061
_X_SERIES, _X_ASYMP = 4.0, 30.0
_N_SERIES, _N_MILLER, _N_ASYMP = 34, 80, 22


def _series_coefficients():
    # DLMF 10.2.2 and 10.8.1 (n = 0, 1) as polynomials in q = -x^2/4, psi(k+1) = -gamma + H_k
    k = np.arange(_N_SERIES)
    lgf = np.array([math.lgamma(i + 1) for i in range(_N_SERIES + 1)])
    c0 = np.exp(-2 * lgf[:-1])  # 1/(k!)^2
    c1 = np.exp(-lgf[:-1] - lgf[1:])  # 1/(k!(k+1)!)
    psi1 = -_EULER + np.concatenate([[0.0], np.cumsum(1.0 / np.arange(1, _N_SERIES))])  # psi(k+1)
    psi2 = psi1 + 1.0 / (k + 1)  # psi(k+2)
    # highest power first, for polyval
    return tuple(np.ascontiguousarray(c[::-1]) for c in (c0, 2 * psi1 * c0, c1, (psi1 + psi2) * c1))


def _miller_weights():
    # J0 + 2 sum J_2k = 1 (DLMF 10.12.4); Neumann (DLMF 10.23):
    # Y0 = (2/pi)[(ln(x/2) + gamma) J0 - 2 sum_k (-1)^k J_2k / k], Y1 = -Y0', i.e.
    # Y1 = -(2/pi) J0/x + (2/pi)(ln(x/2) + gamma) J1 + (2/pi) sum_m w1[m] J_m.
    n = np.arange(_N_MILLER + 1)
    w_norm = np.where((n % 2 == 0) & (n > 0), 2.0, 0.0)
    w_norm[0] = 1.0
    w0 = np.zeros(_N_MILLER + 1)
    w0[2::2] = (-1.0) ** (n[2::2] // 2) / (n[2::2] // 2)
    w1 = np.zeros(_N_MILLER + 1)
    for kk in range(1, _N_MILLER // 2 + 1):  # (-1)^k (J_{2k-1} - J_{2k+1}) / k
        w1[2 * kk - 1] += (-1.0) ** kk / kk
        if 2 * kk + 1 <= _N_MILLER:
            w1[2 * kk + 1] -= (-1.0) ** kk / kk
    return w_norm, w0, w1


def _asymptotic_coefficients():
    # DLMF 10.17.4: H^(2)_nu(x) ~ sqrt(2/(pi x)) e^{-i w} sum_k (-i)^k a_k(nu) / x^k,
    # a_k = prod_{j<=k} (4 nu^2 - (2j - 1)^2) / (k! 8^k); split into real and imaginary parts.
    out = []
    for nu in (0, 1):
        a = np.ones(_N_ASYMP)
        for k in range(1, _N_ASYMP):
            a[k] = a[k - 1] * (4.0 * nu * nu - (2 * k - 1) ** 2) / (k * 8.0)
        ph = (-1j) ** np.arange(_N_ASYMP)
        out.append((np.ascontiguousarray((a * ph.real)[::-1]), np.ascontiguousarray((a * ph.imag)[::-1])))
    return out


_SERIES_C = _series_coefficients()
_MILLER_W = _miller_weights()
_ASYMP_C = _asymptotic_coefficients()


def _series(x):
    q = -(x * x) / 4.0
    j0, s0, t1, s1 = (jnp.polyval(jnp.asarray(c), q) for c in _SERIES_C)
    j1 = (x / 2.0) * t1
    lg = jnp.log(x / 2.0)
    y0 = (2.0 / math.pi) * lg * j0 - s0 / math.pi
    y1 = -2.0 / (math.pi * x) + (2.0 / math.pi) * lg * j1 - (x / (2.0 * math.pi)) * s1
    return j0, j1, y0, y1


def _miller(x):
    # backward recurrence J_{n-1} = (2n/x) J_n - J_{n+1} from n = N (stable downward),
    # accumulating the normalization and Neumann sums on the way down
    w_norm, w0, w1 = (jnp.asarray(w) for w in _MILLER_W)
    zero = jnp.zeros_like(x)

    def step(carry, n):
        jp1, jn, norm, s0, s1, j1 = carry
        norm = norm + w_norm[n] * jn
        s0 = s0 + w0[n] * jn
        s1 = s1 + w1[n] * jn
        j1 = jnp.where(n == 1, jn, j1)
        jm1 = (2.0 * n / x) * jn - jp1
        return (jn, jm1, norm, s0, s1, j1), None

    init = (zero, jnp.full_like(x, 1e-30), zero, zero, zero, zero)  # J_{N+1} = 0, J_N tiny
    (_, j0u, norm, s0, s1, j1u), _ = jax.lax.scan(step, init, jnp.arange(_N_MILLER, 0, -1))
    norm = norm + j0u
    j0, j1, s0, s1 = j0u / norm, j1u / norm, s0 / norm, s1 / norm
    c = jnp.log(x / 2.0) + _EULER
    y0 = (2.0 / math.pi) * (c * j0 - 2.0 * s0)
    y1 = -(2.0 / math.pi) * j0 / x + (2.0 / math.pi) * c * j1 + (2.0 / math.pi) * s1
    return j0, j1, y0, y1


def _asymptotic(x):
    out = []
    r = 1.0 / x
    for nu, (cr, ci) in enumerate(_ASYMP_C):
        s = jnp.polyval(jnp.asarray(cr), r) + 1j * jnp.polyval(jnp.asarray(ci), r)
        w = x - nu * math.pi / 2 - math.pi / 4
        out.append(jnp.sqrt(2.0 / (math.pi * x)) * jnp.exp(-1j * w) * s)
    h0, h1 = out
    return jnp.real(h0), jnp.real(h1), -jnp.imag(h0), -jnp.imag(h1)


@jax.jit
def bessel01(x):
    """(J0, J1, Y0, Y1) at real x > 0 (any shape), pure jnp, float64."""
    x = jnp.asarray(x, jnp.float64)
    xs = jnp.minimum(x, _X_SERIES)
    xm = jnp.clip(x, _X_SERIES, _X_ASYMP)
    xa = jnp.maximum(x, _X_ASYMP)
    rs, rm, ra = _series(xs), _miller(xm), _asymptotic(xa)
    return tuple(jnp.where(x <= _X_SERIES, a, jnp.where(x <= _X_ASYMP, b, c)) for a, b, c in zip(rs, rm, ra))


@jax.custom_jvp
def hankel2_01(k):
    """(H0^(2)(k), H1^(2)(k)): Hankel functions of the second kind, orders 0 and 1.

    k: real array (> 0), any shape; returns two complex128 arrays of that shape,
    H_n = J_n - i Y_n. Pure jnp (see :func:`bessel01`); derivatives from the Bessel
    identities (any order, forward and reverse).
    """
    j0, j1, y0, y1 = bessel01(jnp.maximum(jnp.asarray(k, dtype=jnp.float64), _K_TINY))
    return j0 - 1j * y0, j1 - 1j * y1


@hankel2_01.defjvp
def _hankel2_01_jvp(primals, tangents):
    (k,), (dk,) = primals, tangents
    k = jnp.asarray(k, dtype=jnp.float64)
    h0, h1 = hankel2_01(k)
    dk = jnp.asarray(dk, dtype=jnp.float64)
    # d/dk H0 = -H1;  d/dk H1 = H0 - H1/k  (DLMF 10.6.2 with nu = 1)
    return (h0, h1), (-h1 * dk, (h0 - h1 / k) * dk)


def theodorsen(k):
    """Theodorsen's function C(k) = F + iG = H1^(2)(k) / (H1^(2)(k) + i H0^(2)(k)).

    k = omega b / u0 (-), real array > 0. Returns complex C(k), same shape.
    C -> 1 as k -> 0 and C -> 1/2 as k -> inf; G < 0 (a lag). (docs/model.md section 5,
    the paper's Eq. 8; Bisplinghoff-Ashley-Halfman Eq. 5-328.)
    """
    _check_k(k)
    h0, h1 = hankel2_01(k)
    # 1/(1 + i H0/H1): no inf/inf as k -> 0, where H1 grows like 2i/(pi k).
    return 1.0 / (1.0 + 1j * (h0 / h1))


def sears(k):
    """Sears' function S(k) = [J0(k) - i J1(k)] C(k) + i J1(k), referred to midchord.

    k = omega b / u0 (-), real array > 0. Returns complex S(k), same shape; equal to
    2 / (pi k (H0^(2) - i H1^(2))). S -> 1 as k -> 0, |S| -> 0 as k -> inf. Referred
    to the leading edge it is S e^(-ik). (docs/model.md section 5, the paper's Eq. 8.)
    """
    _check_k(k)
    h0, h1 = hankel2_01(k)
    c = 1.0 / (1.0 + 1j * (h0 / h1))
    j0, j1 = jnp.real(h0), jnp.real(h1)
    return (j0 - 1j * j1) * c + 1j * j1


def lag_function(k, lam):
    """Frequency response of ONERA's circulation lag, C1(k) = lam / (lam + i k).

    k = omega b / u0 (-), lam = lambda_l (-). Complex, a lag (negative imaginary part);
    -> 1 as k -> 0 and -> 0 as k -> inf. (docs/model.md section 6; the OCR prints +i.)
    """
    return lam / (lam + 1j * k)


def apply_transfer(h, x, x_dot, omega):
    """A complex transfer h = F + iG acting, in real time, on a signal x(t) that
    oscillates at angular frequency omega (rad/s): F x + (G/omega) x_dot.

    Exact for x = Re(X e^(i omega t)) (then h x is Re(h X e^(i omega t))). x and x_dot
    in any unit u and u/s give the result in u. At omega = 0 it returns Re(h) x (the
    G/omega term of a lag with G(0) = 0 is dropped). Broadcasts over arrays.
    (docs/model.md section 5.)
    """
    omega = jnp.asarray(omega, dtype=jnp.float64)
    zero = omega == 0.0
    safe = jnp.where(zero, 1.0, omega)
    return jnp.real(h) * x + jnp.where(zero, 0.0, jnp.imag(h) / safe) * x_dot


def _two_exp(s, coeffs):
    s = jnp.asarray(s, dtype=jnp.float64)
    (a1, b1), (a2, b2) = coeffs
    return 1.0 - a1 * jnp.exp(-b1 * s) - a2 * jnp.exp(-b2 * s)


def wagner_jones(s, coeffs=WAGNER_JONES):
    """Wagner's indicial lift, R.T. Jones' approximation 1 - 0.165 e^(-0.0455 s)
    - 0.335 e^(-0.3 s); s = u0 t / b (semichords travelled, -). (docs/model.md section 7;
    the OCR's first exponent 0.462 is a misprint.)"""
    return _two_exp(s, coeffs)


def kussner_sears_sparks(s, coeffs=KUSSNER_SEARS_SPARKS):
    """Kussner's sharp-edged-gust lift, Sears-Sparks' approximation 1 - 0.5 e^(-0.13 s)
    - 0.5 e^(-s); s = u0 t / b (-). (docs/model.md section 7.)"""
    return _two_exp(s, coeffs)


#: s values per block of the indicial quadrature (host memory about 33 MB for Kussner's)
_S_ROWS = 16


def _indicial_exact(s, transfer, n_per_unit=400, k_max=None):
    """(2/pi) int_0^inf Re(H(k)) sin(k s)/k dk for s > 0 (host-side, NumPy).

    Re(H(k)) - its k -> inf limit h_inf is integrated numerically on [0, k_max]
    (Gauss-Legendre panels on a log grid, then uniform), and the limit's part,
    (2/pi) h_inf int_0^inf sin(ks)/k dk = h_inf, is added exactly. The remainder
    beyond k_max is below 1e-5 for the k_max used.
    """
    from scipy.special import hankel2, jv

    s = np.atleast_1d(numbers("s", s, lo=0.0, hi=100.0,
                              allowed="semichords in [0, 100] (the quadrature resolves sin(ks) there)"))

    def re_h(k):
        h0, h1 = hankel2(0, k), hankel2(1, k)
        c = h1 / (h1 + 1j * h0)
        if transfer == "wagner":
            return c.real
        # Sears referred to the leading edge (gust front there at s = 0): the
        # response is causal, so the sine representation holds.
        s_mid = (jv(0, k) - 1j * jv(1, k)) * c + 1j * jv(1, k)
        return (s_mid * np.exp(-1j * k)).real

    h_inf = 0.5 if transfer == "wagner" else 0.0
    # Re(C) - 1/2 ~ k^-2 but Re(S e^-ik) ~ k^-1/2: the Kussner tail needs a longer range
    k_max = k_max or (400.0 if transfer == "wagner" else 4000.0)
    # panels: log-spaced below 1 (Re H has a k log k cusp at 0), then width 0.25
    edges = np.concatenate([np.geomspace(1e-9, 1.0, 60), np.arange(1.25, k_max + 1e-9, 0.25)])
    xg, wg = np.polynomial.legendre.leggauss(16)
    lo, hi = edges[:-1], edges[1:]
    kk = (0.5 * (hi - lo)[:, None] * xg[None, :] + 0.5 * (hi + lo)[:, None]).ravel()
    ww = (0.5 * (hi - lo)[:, None] * wg[None, :]).ravel()
    gw = (re_h(kk) - h_inf) / kk * ww
    # rows of 16 s values: each row's sum is the same, without the (n_s, 256k) temporaries
    # (800 MB at n_s = 401) whose memory traffic made it four times slower
    rows = [(np.sin(np.outer(s[i:i + _S_ROWS], kk)) * gw).sum(axis=1) for i in range(0, s.size, _S_ROWS)]
    out = (2.0 / math.pi) * np.concatenate(rows) + h_inf
    # [0, 1e-9]: Re H - h_inf ~ H(0) - h_inf, sin(ks)/k ~ s: negligible (< 1e-8 s)
    return out


def wagner_exact(s):
    """Wagner's exact indicial lift phi(s) = (2/pi) int_0^inf F(k) sin(ks)/k dk,
    s = u0 t / b > 0 (-). NumPy array (host-side)."""
    return _indicial_exact(s, "wagner")


def kussner_exact(s):
    """Kussner's exact indicial lift psi(s) = (2/pi) int_0^inf Re[S(k) e^(-ik)] sin(ks)/k dk:
    Sears' function referred to the leading edge, s = u0 t / b > 0 (-) counted from
    the gust front's arrival at the leading edge. NumPy array (host-side).

    (Referred to midchord, as S is usually tabulated, the response would start at
    s = -1 and the sine integral would not represent it.)"""
    return _indicial_exact(s, "kussner")

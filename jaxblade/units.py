"""Unit conversions, and Table 1 of the paper in its own (inch-pound-second) units.

SI is used everywhere inside jaxblade. This module is the only place that knows
about inches, pounds and degrees; Table 1 is written here as printed and converted
once.
"""

from __future__ import annotations

import math

INCH = 0.0254  # m
LBF = 4.4482216152605  # N
#: 1 lbf*s^2/in^2 (mass per length, Table 1's m) in kg/m.
LBF_S2_PER_IN2 = LBF / INCH**2  # = 6894.76 kg/m
#: 1 lb*in^2 (Table 1's GJ: stiffness, lbf*in^2) in N*m^2.
LBF_IN2 = LBF * INCH**2
#: 1 lbf*in/rad in N*m/rad.
LBF_IN = LBF * INCH
DEG = math.pi / 180.0  # rad
G_STANDARD = 9.80665  # m/s^2
RHO_AIR = 1.225  # kg/m^3

# Table 1 of Tang & Dowell (1995), as printed (the OCR's unit strings repaired).
TABLE1_IPS = {
    "R_in": 19.68,
    "b_in": 1.57,
    "omega_z_hz": 10.0,  # first flap natural frequency
    "omega_x_hz": 17.8,  # first torsion natural frequency
    "GJ_lb_in2": 0.25e4,
    "m_lb_s2_per_in2": 0.47e-4,
    "K_m_in": 1.149,
    "K_phi_lb_in_per_rad": 18.62,
    "e_in": 0.315,
    "ab_in": -0.63,
}


def inch_to_m(x):
    return x * INCH


def deg2_per_hz_to_rad2_per_hz(g):
    """One-sided PSD of an angle: deg^2/Hz -> rad^2/Hz."""
    return g * DEG**2


def rad2_per_hz_to_deg2_per_hz(g):
    return g / DEG**2


def table1_si() -> dict:
    """Table 1 converted to SI (m, kg/m, N*m^2, N*m/rad, Hz); ``a`` dimensionless."""
    t = TABLE1_IPS
    b = t["b_in"] * INCH
    return {
        "R": t["R_in"] * INCH,
        "b": b,
        "omega_z_hz": t["omega_z_hz"],
        "omega_x_hz": t["omega_x_hz"],
        "GJ": t["GJ_lb_in2"] * LBF_IN2,
        "m": t["m_lb_s2_per_in2"] * LBF_S2_PER_IN2,
        "K_m": t["K_m_in"] * INCH,
        "K_phi": t["K_phi_lb_in_per_rad"] * LBF_IN,
        "e": t["e_in"] * INCH,
        # ab is the elastic-axis offset aft of midchord as a length.
        "a": t["ab_in"] / t["b_in"],
    }

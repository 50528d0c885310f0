"""Reference values used by the tests, each with its source.

Recompute from definitions where a test can; these are the textbook numbers.
"""

# Clamped-free beam: roots of cos(l) cosh(l) = -1 (Blevins, Formulas for Natural
# Frequency and Mode Shape, table 8-1).
CLAMPED_FREE_ROOTS = (1.875104069, 4.694091133, 7.854757438, 10.99554073)

# Self-weight buckling of an upright cantilever, (q L^3 / EI)_cr = 7.837
# (Greenhill; Timoshenko & Gere, Theory of Elastic Stability, sec. 2.10).
SELF_WEIGHT_BUCKLING = 7.837

# Theodorsen C(k) = F + iG (recomputed with scipy.special.hankel2 in shared/REFERENCE_VALUES.md;
# Bisplinghoff, Ashley & Halfman, table 5-1).
THEODORSEN_TABLE = {
    0.05: (0.90901, -0.13064),
    0.1: (0.83192, -0.17230),
    0.2: (0.72758, -0.18862),
    0.5: (0.59794, -0.15071),
    1.0: (0.53943, -0.10027),
    2.0: (0.51295, -0.05769),
    5.0: (0.50240, -0.02460),
}

# Sears S(k), |S| and arg S in degrees, referred to midchord.
SEARS_TABLE = {
    0.05: (0.91422, -8.07),
    0.1: (0.83735, -11.26),
    0.2: (0.71949, -12.82),
    0.5: (0.52648, -4.80),
    1.0: (0.38957, 18.86),
    2.0: (0.28012, 73.07),
}

# Exact indicial functions at s semichords: (Wagner, Kussner) from
# (2/pi) int Re(H(k)) sin(ks)/k dk.
INDICIAL_EXACT = {1: (0.6006, 0.4167), 2: (0.6693, 0.5508), 4: (0.7580, 0.6945),
                  10: (0.8750, 0.8561), 20: (0.9366, 0.9312)}

# Flutter of the HALE wing of Patil, Hodges & Cesnik (2001, J. Aircraft 38(1)), linear
# (undeformed) analysis with Peters' finite-state inflow: U_F (m/s), omega_F (rad/s).
HALE_FLUTTER = (32.21, 22.61)

# Flutter of the Goland wing (Goland 1945, J. Appl. Mech. 12; as quoted by Patil, Hodges &
# Cesnik 2001): U_F (m/s), omega_F (rad/s).
GOLAND_FLUTTER = (137.2, 70.7)

# ---- general blades (issue 15): published wings, each clamped, no gravity, strip theory.
# The Goland wing, clean (no tip store): Goland, M., "The flutter of a uniform cantilever
# wing", J. Appl. Mech. 12(4), 1945, A197-A208; its data as tabulated by Patil & Hodges
# (e.g. "Limit cycle oscillations in high-aspect-ratio wings", J. Fluids Struct. 15,
# 2001): semispan 20 ft, chord 6 ft, elastic axis 33 % chord, centroid 43 % chord,
# m = 35.71 kg/m, I = 8.64 kg m, EI = 9.77e6 N m^2, GJ = 0.987e6 N m^2, sea level.
GOLAND = dict(span_m=6.096, semichord_m=0.9144, EI=9.77e6, GJ=0.987e6, m=35.71, I=8.64,
              cg_aft_of_ea_m=0.18288, a=-0.34, rho=1.225)
# Goland's flutter speed and frequency (Theodorsen strip theory, exact modes), as quoted
# in the literature above: 137 m/s (450 ft/s), 70.7 rad/s.
GOLAND_FLUTTER_M_S, GOLAND_FLUTTER_RAD_S = GOLAND_FLUTTER
# Its natural frequencies as quoted with the flutter results (rad/s): bending 1, torsion 1,
# bending 2.
GOLAND_FREQUENCIES_RAD_S = (49.6, 97.0, 248.0)

# The HALE wing: Patil, M. J., Hodges, D. H. & Cesnik, C. E. S., "Nonlinear
# aeroelasticity and flight dynamics of high-altitude long-endurance aircraft",
# J. Aircraft 38(1), 2001, 88-94: semispan 16 m, chord 1 m, elastic axis and centroid at
# midchord, m = 0.75 kg/m, I = 0.1 kg m, EI (flap) 2e4 N m^2, GJ 1e4 N m^2,
# rho = 0.0889 kg/m^3 (20 km). Linear flutter: 32.21 m/s, 22.61 rad/s.
HALE = dict(span_m=16.0, semichord_m=0.5, EI=2.0e4, GJ=1.0e4, m=0.75, I=0.1, rho=0.0889)
HALE_FLUTTER_M_S, HALE_FLUTTER_RAD_S = HALE_FLUTTER
# Its uncoupled (e = 0) frequencies in closed form, rad/s: flap beta_j^2 sqrt(EI/(m L^4))
# with CLAMPED_FREE_ROOTS, torsion (2j-1) pi/(2L) sqrt(GJ/I).

# A uniform cantilever rotating about its root (no hub offset, flap only): the first three
# flap frequencies omega / sqrt(EI / (m R^4)) at the speeds lambda = Omega_R /
# sqrt(EI / (m R^4)) = 0, 1, ..., 12. Wright, Smith, Thresher & Wang (1982), "Vibration
# modes of centrifugally stiffened beams", J. Appl. Mech. 49, 197-202 (their uniform
# cantilever, by the Frobenius series); Hodges & Rutkowski (1981), "Free-vibration analysis
# of rotating beams by a variable-order finite-element method", AIAA J. 19(11), 1459-1466,
# the same to the digits given. Mode 1 as two independent public codes quote it in their tests (a
# 1-D finite-element code's rotating-beam example and a rotor code's validation campaign,
# digit for digit the same). Modes 2 and 3 were not found in this project's reference
# index: they are typed from the table as it is reproduced in the rotating-beam
# literature, and tests/structure/test_rotation.py checks every entry against our own
# series (tests/beam_series.py) to the table's last digit.
ROTATING_CANTILEVER_FLAP1 = {0: 3.5160, 1: 3.6816, 2: 4.1373, 3: 4.7973, 4: 5.5850, 5: 6.4495, 6: 7.3604,
                             7: 8.2996, 8: 9.2568, 9: 10.2257, 10: 11.2023, 11: 12.1843, 12: 13.1702}
ROTATING_CANTILEVER_FLAP2 = {0: 22.0345, 1: 22.1810, 2: 22.6149, 3: 23.3203, 4: 24.2733, 5: 25.4461,
                             6: 26.8091, 7: 28.3341, 8: 29.9954, 9: 31.7705, 10: 33.6404, 11: 35.5890,
                             12: 37.6031}
ROTATING_CANTILEVER_FLAP3 = {0: 61.6972, 1: 61.8418, 2: 62.2732, 3: 62.9850, 4: 63.9668, 5: 65.2050,
                             6: 66.6840, 7: 68.3860, 8: 70.2930, 9: 72.3867, 10: 74.6493, 11: 77.0638,
                             12: 79.6145}
ROTATING_CANTILEVER_FLAP = (ROTATING_CANTILEVER_FLAP1, ROTATING_CANTILEVER_FLAP2, ROTATING_CANTILEVER_FLAP3)

"""The periodic steady state of the T-periodic blade systems (docs/model.md section 9).

``floquet``: monodromy matrices, Floquet multipliers and the one stability check;
``steady``: the periodic steady state and the response from rest of a harmonically
forced periodic linear system; ``responses``: Eqs. 27-29 (variances from the bins'
responses), the azimuth grids, bin weights and the VarianceResult they make;
``exact``: the exact periodic steady-state variances of the classical (Eq. 16) and
ONERA (Eq. 17) models; ``timefreq``: the paper's time-frequency method (from rest),
with random parametric excitation. ``timefreq`` imports ``exact``, never the reverse.
"""

"""The stall figures (jaxblade/plots/stall.py, jaxblade/plots/distribution.py) draw and
save: each returns a bare Figure whose PNG is written and non-trivial, from inputs built
here without a compile (a synthetic loop, Gaussian records, the theta0 study's CSV)."""

import csv
import math
import os

import numpy as np

from jaxblade.analysis.distribution import distribution_of_records
from jaxblade.analysis.limit_cycle import LimitCycleTable
from jaxblade.plots.distribution import plot_crossings, plot_tip_pdf
from jaxblade.plots.stall import plot_limit_cycle, plot_loop, plot_theta0_study
from jaxblade.results import StallLoop

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _written(fig, path):
    fig.savefig(path, dpi=60)
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC and len(data) > 5000
    return fig


def test_loop_figure_is_written_with_its_reference(tmp_path):
    t = np.linspace(0.0, 1.0, 200, endpoint=False)
    alpha = np.radians(10.0 + 8.0 * np.sin(2 * math.pi * t))
    cl_static = 2 * math.pi * np.minimum(alpha, np.radians(12.0))
    cl = cl_static + 0.2 * np.cos(2 * math.pi * t)  # a loop: dynamic lift off the static curve
    loop = StallLoop(t=t, alpha=alpha, cl=cl, cm=0 * cl, cl_static=cl_static, cm_static=0 * cl, k=0.1,
                     omega=2 * math.pi, stats={}, settle={})
    fig = _written(plot_loop(loop, reference=(np.degrees(alpha[::10]), cl[::10])), tmp_path / "loop.png")
    ax = fig.axes[0]
    assert len(ax.get_legend().get_texts()) == 4  # static, dynamic, reference, max C_L
    assert f"{cl.max():.3f}" in ax.get_legend().get_texts()[-1].get_text()


def test_tip_pdf_figure_is_written_with_the_moments_in_its_legend(tmp_path):
    rng = np.random.default_rng(0)
    y = rng.standard_normal((400, 4, 16))  # 4 cycles of 100 samples, w, phi and their rates, 16 realizations
    d = distribution_of_records(y, 100, 1e-3)
    fig = _written(plot_tip_pdf(d), tmp_path / "pdf.png")
    assert len(fig.axes) == 2
    for k, ax in enumerate(fig.axes):
        text = ax.get_legend().get_texts()[0].get_text()
        assert f"kurtosis {d.kurtosis[k]:.3f}" in text and f"skewness {d.skewness[k]:+.3f}" in text
        assert ax.get_yscale() == "log"


def test_crossings_figure_draws_the_rates_beside_rices_curve(tmp_path):
    """The level-crossing figure: per output, the measured rates at the levels (error
    bars) beside Rice's nu0 exp(-a^2/2) with nu0 = sigma_xdot / (2 pi sigma_x), and the
    peak density beside Rice's and Rayleigh's."""
    rng = np.random.default_rng(0)
    y = rng.standard_normal((400, 4, 16))
    d = distribution_of_records(y, 100, 1e-3, levels=(-1.0, 0.0, 1.0))
    fig = _written(plot_crossings(d), tmp_path / "crossings.png")
    assert len(fig.axes) == 4
    for k in range(2):
        ax = fig.axes[k]  # the top row: the crossings
        nu0 = d.sigma_rate[k] / (2 * math.pi * d.sigma[k])
        rice = ax.get_lines()[-1]  # the dashed curve, after the error bars' lines
        a, r = rice.get_xdata(), rice.get_ydata()
        np.testing.assert_allclose(r, nu0 * np.exp(-0.5 * a**2), rtol=1e-12)
        assert ax.get_yscale() == "log" and len(ax.containers) == 1


def test_theta0_figure_is_written_from_the_studys_csv(tmp_path):
    with open(os.path.join(ROOT, "benchmarks", "results", "stall_theta0.csv"), newline="") as fh:
        rows = list(csv.DictReader(fh))
    columns = {k: [float(r[k]) for r in rows] for k in rows[0]}
    fig = _written(plot_theta0_study(columns, title="t"), tmp_path / "theta0.png")
    assert len(fig.axes) == 2
    for ax in fig.axes:
        assert len(ax.containers) == 2  # linear and stall, each with its error bars
        x = ax.containers[0].lines[0].get_xdata()
        assert np.array_equal(x, columns["theta0_deg"])


def test_limit_cycle_figure_is_written_one_line_a_theta0(tmp_path):
    u = np.array([17.0, 19.0, 20.0, 21.0] * 2)
    th = np.radians([2.0] * 4 + [10.0] * 4)
    status = ("decayed", "decayed", "limit cycle", "diverged", "decayed", "unsettled", "limit cycle", "diverged")
    amp = np.array([0.0, 0.0, 0.2, 0.0, 0.0, 1e-4, 0.007, 0.0])
    z = np.zeros(8)
    t = LimitCycleTable(u0=u, theta0=th, status=status, amp_w=amp / 8, amp_phi=amp, rms_w=z, rms_phi=z, mean_w=z,
                        mean_phi=z, freq_hz=z, drift=z, growth_per_s=z, linear_max_re_per_s=z, settings={})
    fig = _written(plot_limit_cycle(t), tmp_path / "lco.png")
    assert [len(ax.get_legend().get_texts()) for ax in fig.axes] == [2, 2]

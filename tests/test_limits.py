"""Resource limits (jaxblade.limits): what a work refusal says it counted."""

import glob

import pytest

from jaxblade import limits
from jaxblade.errors import InputError


def test_work_refusal_is_an_estimated_run_time_with_its_parts():
    """issue 32: the step maps' estimate counts each substep's latency, so the refusal says
    'an estimated run time' and splits it into the arithmetic at OPS_PER_SECOND and the
    latency, not 'floating-point operations' alone. 100 x 65536 substeps at 300 us are
    1966 s of latency; 30 m^3 operations a substep (m = 13) are 4.32e11 operations."""
    est = limits.step_map_estimate(100, 65536, 13)
    assert est["latency_s"] == pytest.approx(100 * 65536 * limits.SUBSTEP_SECONDS)
    with pytest.raises(InputError) as e:
        limits.check_resources("lambda", 2e4, **est)
    text = e.value.allowed
    ops = 100 * 65536 * 30 * 13**3
    assert f"{ops:.3g} floating-point operations" in text and "plus 1.97e+03 s of the sequential steps" in text
    total = est["latency_s"] + ops / limits.OPS_PER_SECOND
    assert f"an estimated run time of about {total:.3g} s" in text and "budget's 600 s" in text
    # an estimate of arithmetic alone names no latency
    with pytest.raises(InputError) as e:
        limits.check_resources("--duration", 1e7, work=6e12)
    assert "about 1.8e+03 s on one core (6e+12 floating-point operations at 3.33 GFLOP/s)" in e.value.allowed
    assert "latency" not in e.value.allowed


def test_work_limit_variable_refused_by_name(monkeypatch):
    monkeypatch.setenv(limits.WORK_ENV, "abc")
    with pytest.raises(InputError) as e:
        limits.work_limit()
    assert e.value.name == "JAXBLADE_WORK_LIMIT" and "operations" in e.value.allowed and "'off'" in e.value.allowed


@pytest.mark.slow
def test_flutter_sweep_refused_at_an_absurd_size_before_any_compile(capsys):
    """Issue 29: a flutter sweep's memory is predicted (limits.flutter_estimate) and refused
    before anything compiles: --grid 100000 with 20 + 20 modes and 200 elements is an
    ONERA state of 280, 48 x 280^2 bytes a speed, 376 GB; the refusal names --grid (the
    size furthest above its default) and the machine's limit. The classical p-k sweep
    of 40 roots at 3201 speeds is refused by its work."""
    from jaxblade.cli.main import main

    argv = ["flutter", "--grid", "100000", "--n-flap", "20", "--n-torsion", "20", "--n-elements", "200"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "--grid" in err and "376 GB" in err and "of this machine's" in err and err.count("\n") == 1, err
    est = limits.flutter_estimate("classical", 3201, 3201, 40, 280, 96)
    assert est["work"] > limits.WORK_BUDGET and est["memory_bytes"] < 1e9


def test_rotor_sweep_refused_at_an_absurd_lowest_speed(capsys):
    """Issue 29: a rotor's stability sweep (flutter --case ROTOR) counts the RK4 steps of
    its lowest speed's revolution (the most of the sweep): from 1e-3 rad/s the rotor
    example's revolution takes some 1e8 steps, beyond the work budget; refused naming
    --speed-min before the sweep compiles."""
    from jaxblade.cli.main import main

    assert main(["flutter", "--case", "examples/rotor_blade.toml", "--speed-min", "1e-3"]) == 2
    err = capsys.readouterr().err
    assert "--speed-min" in err and "rotor stability sweep" in err and "work budget" in err, err


def test_fan_refused_beyond_the_work_budget(monkeypatch, capsys):
    """Issue 29: the fan's work (limits.fan_estimate: per rotation speed the assembly and
    eigensolve, at the asked-for and the truncation check's sizes) is checked before any
    compile: with a budget of 1e6 operations (JAXBLADE_WORK_LIMIT) the rotor example's fan
    is refused, naming the mode count furthest above its default (its 6 flap modes)."""
    from jaxblade.cli.main import main

    monkeypatch.setenv(limits.WORK_ENV, "1e6")
    assert main(["fan", "--case", "examples/rotor_blade.toml"]) == 2
    err = capsys.readouterr().err
    assert "--n-flap" in err and "fan diagram" in err and "work budget" in err, err


@pytest.mark.slow
@pytest.mark.parametrize("path", sorted(glob.glob("examples/*.toml")))
def test_the_examples_flutter_and_fan_defaults_are_within_the_limits(path):
    """Issue 29: every example's flutter sweep (both models, the default 200 speeds, the
    refined grid's cap: the check flutter_search makes) and fan (16 speeds, the
    truncation check's sizes) are within the memory and work limits."""
    from jaxblade.analysis.flutter import check_flutter_resources
    from jaxblade.analysis.truncation import finer_case
    from jaxblade.casefile import read_case

    case = read_case(path)
    for model in ("onera", "classical"):
        check_flutter_resources(model, 200, case=case)  # no InputError
    if case.rotor is not None:  # flutter's rotor sweep: 40 speeds from 0.1 to 4 times the case's
        from jaxblade.analysis.rotor_stability import check_sweep_resources

        w = float(case.rotor.speed)
        check_sweep_resources(case, 0.1 * w, 4.0 * w, 40)  # no InputError
    finer = finer_case(case)[0]
    sz = case.sizes
    est = limits.fan_estimate(16, sz.n_dof, sz.n_dof if finer is None else finer.sizes.n_dof, sz.n_quad)
    assert limits.within(**est), est

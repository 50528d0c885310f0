"""Case files: the packaged ones parse; a broken one names the key and the file."""

import dataclasses
import math
import json
from pathlib import Path

import jax
import numpy as np
import pytest

import jaxblade
from jaxblade import Blade
from jaxblade.casefile import CaseFileError, load_case, paper_case_paths, parse_case, to_case
from jaxblade.cli.output import case_echo


def test_every_figure_has_a_packaged_case():
    nums = sorted(load_case(p)["figure"]["number"] for p in paper_case_paths())
    assert nums == list(range(2, 14))


def test_quick_overrides_apply():
    p = next(p for p in paper_case_paths() if p.stem.startswith("fig08"))
    full, quick = load_case(p), load_case(p, quick=True)
    assert quick["run"]["realizations"] < full["run"]["realizations"]
    assert full["run"]["dt_s"] == pytest.approx(1 / 800)


@pytest.mark.parametrize("text,key", [
    ('[figure]\nkind = "variance"\n[flow]\nu0 = 23.0\n', "flow.u0"),  # unknown key
    ('[figure]\nkind = "variance"\n[flow]\nu0_m_s = "fast"\n', "flow.u0_m_s"),  # wrong type
    ('[figure]\nkind = "variance"\n[flow]\nmu = 1.5\n', "flow.mu"),  # out of range
    ('[figure]\nkind = "variance"\n[run]\nrealizations = 0\n', "run.realizations"),
    ('[figure]\nkind = "variance"\n[run]\nmethods = ["magic"]\n', "run.methods"),
    ('[figure]\nkind = "nonsense"\n', "figure.kind"),
    ('[figure]\nkind = "variance"\n[gust]\nband_hz = [40.0, 0.0]\n', "gust.band_hz"),
    ('[figure]\nkind = "variance"\n[blade]\nraw = 1\n', "blade.raw"),
    ('[figure]\nkind = "variance"\n[wing]\nspan = 1\n', "[wing]"),
    ('[figure]\nnumber = 3\n', "figure.kind"),
    ('[figure\nkind = "variance"\n', "syntax"),
])
def test_broken_case_file_names_key_and_file(tmp_path, text, key):
    p = tmp_path / "broken.toml"
    p.write_text(text)
    with pytest.raises(CaseFileError) as e:
        load_case(p)
    msg = str(e.value)
    assert key in msg and "broken.toml" in msg


@pytest.mark.parametrize("text, message", [
    ('[flow]\nmu = 0.2\n', "this file has no [figure] table: use `jaxblade variance --case"),
    ('[figure]\nkind = "variance"\n', "figure.number is required"),
    ('[figure]\nnumber = 3\n', "figure.kind is required"),
    ('[figure]\nnumber = 3\nkind = "variance"\n[blade]\nsemichord_m = 0.2\n', "blade.span_m is required"),
    ('[figure]\nnumber = 3\nkind = "variance"\n[rotor]\nhub_radius_m = 0.2\n', "rotor.speed_rad_s is required"),
    ('[figure]\nnumber = 3\nkind = "variance"\n[gust]\nspectrum = "dryden"\nsigma_m_s = 1.0\n',
     "gust.length_scale_m is required"),
])
def test_a_missing_key_or_table_is_named_as_missing(tmp_path, text, message):
    """What is missing reads as missing ("... is required", "no [figure] table"), never
    as "= None is not allowed" nor a KeyError."""
    p = tmp_path / "short.toml"
    p.write_text(text)
    with pytest.raises(CaseFileError) as e:
        load_case(p)
    assert message in str(e.value) and str(p) in str(e.value) and "None" not in str(e.value)


def test_parse_fills_defaults():
    c = parse_case({"figure": {"kind": "variance", "number": 8}})
    assert c["flow"]["u0_m_s"] == 23.0 and c["gust"]["bins"] == 40 and c["blade"]["n_elements"] == 4


# ------------------------------------------------------------ one vocabulary: Case <-> case file

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.toml"))


def _toml(tables: dict) -> str:
    """A minimal TOML writer for the echo's values (numbers, strings, flags, flat lists,
    one level of sub-table); repr of a float reads back to the same float."""
    def val(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v + '"'
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        return repr(v)

    lines = []
    for name, table in tables.items():
        lines.append(f"[{name}]")
        lines += [f"{k} = {val(v)}" for k, v in table.items() if not isinstance(v, dict)]
        for k, sub in ((k, v) for k, v in table.items() if isinstance(v, dict)):
            lines.append(f"[{name}.{k}]")
            lines += [f"{kk} = {val(vv)}" for kk, vv in sub.items()]
    return "\n".join(lines) + "\n"


def _same_case(a, b):
    """The same Case: the same structure and statics, every leaf within the last digits
    of the deg and Hz conversions of the case file's units."""
    la, ta = jax.tree_util.tree_flatten(a)
    lb, tb = jax.tree_util.tree_flatten(b)
    assert ta == tb
    for x, y in zip(la, lb):
        np.testing.assert_allclose(np.asarray(y, float), np.asarray(x, float), rtol=4e-16, atol=0)


@pytest.mark.slow
@pytest.mark.parametrize("path", [*EXAMPLES, *paper_case_paths()], ids=lambda p: p.stem)
def test_a_case_echo_written_as_toml_loads_back_to_the_same_case(tmp_path, path):
    """jaxblade.load_case gives the file's Case; its JSON echo, written as TOML, is a case
    file that loads back to the same Case (the examples and the packaged cases). A shaped
    spectrum (Dryden, von Karman, a table) is echoed per bin under ``spectrum_of_bins``
    and ``psd_per_bin_deg2_hz``: the Case keeps the bins' values, not sigma and L, so
    such an echo is refused as a case file by name rather than read as something else."""
    case = jaxblade.load_case(path)
    _same_case(case, to_case(load_case(path, figure=False)))
    if case.gust.alpha_spectrum != "flat":
        echo = case_echo(case)["gust"]
        assert echo["spectrum_of_bins"] == case.gust.alpha_spectrum and len(echo["psd_per_bin_deg2_hz"]) == \
            case.gust.n_bins
        p = tmp_path / "echo.toml"
        p.write_text(_toml(json.loads(json.dumps(case_echo(case)))))
        with pytest.raises(CaseFileError, match="spectrum_of_bins"):
            jaxblade.load_case(p)
        return
    echo = json.loads(json.dumps(case_echo(case)))  # as a JSON consumer reads it
    p = tmp_path / "echo.toml"
    p.write_text(_toml(echo))
    _same_case(case, jaxblade.load_case(p))


def test_the_built_in_cases_round_trip(tmp_path):
    """default_case (the calibrated blade, a radius of gyration), the raw blade with the
    centroid aft, and a Python blade with an inertia table and a damped, hanging root."""
    own = Blade(R=3.0, b=0.2, EI=1e4, GJ=5e3, m=np.array([4.0, 2.0]), K_m=None, I=np.array([0.03, 0.01]),
                K_phi=300.0, root="spring", e=0.01, a=-0.1, g=-9.81, zeta=0.02, r_stations=np.array([0.0, 1.0]))
    for i, case in enumerate([jaxblade.default_case(), jaxblade.default_case(raw=True, centroid="aft", mu=0.3),
                              dataclasses.replace(jaxblade.default_case(), blade=own)]):
        p = tmp_path / f"c{i}.toml"
        p.write_text(_toml(json.loads(json.dumps(case_echo(case)))))
        _same_case(case, jaxblade.load_case(p))


def test_the_blade_defaults_are_one_set(tmp_path):
    """A case file's blade of one's own and Python's Blade with the same values are the same
    blade: root clamped, no gravity, no damping, the inertia as given, by either door."""
    p = tmp_path / "own.toml"
    p.write_text("[blade]\nspan_m = 6.0\nsemichord_m = 0.25\nEI_N_m2 = 2.0e4\nGJ_N_m2 = 1.0e4\nmass_kg_m = 5.0\n"
                 "inertia_kg_m = 0.05\ncg_ahead_of_ea_m = -0.01\nea_aft_of_midchord = 0.1\n")
    from_file = jaxblade.load_case(p).blade
    from_python = Blade(R=6.0, b=0.25, EI=2.0e4, GJ=1.0e4, m=5.0, I=0.05, e=-0.01, a=0.1)
    assert from_file == from_python
    assert (from_python.root, from_python.g, from_python.zeta, from_python.K_m) == ("clamped", 0.0, 0.0, None)


def test_rotor_unused_keys_are_the_keys_that_change_nothing(tmp_path):
    """With a [rotor], rotor_unused_keys lists the typed [flow] keys the rotor's stream
    replaces (and flow.u0_m_s with a flat or tabulated gust), the body-fixed field's [rotor] keys;
    and each listed [flow] key indeed changes nothing in the case solved (the rotor's
    reference flow and the gust), while flow.u0_m_s with a Dryden gust does (it turns
    w_G into alpha_G) and is not listed. Without a [rotor], nothing is listed."""
    from jaxblade.systems.build import rotor_case
    from jaxblade.casefile import rotor_unused_keys

    blade = Path("examples/rotor_blade.toml").read_text().split("[rotor]")[0]
    rotor = '[rotor]\nrpm = 750.0\nadvance_ratio = 0.05\ncollective_deg = 3.0\n'

    def solved(extra, gust=""):
        p = tmp_path / "c.toml"
        p.write_text(blade + rotor + "[flow]\nrho_kg_m3 = 1.2\n" + extra + gust)
        c = rotor_case(to_case(load_case(p, figure=False)))
        return c.flow, c.gust

    def same(a, b):
        return all(np.allclose(np.asarray(x, float), np.asarray(y, float))
                   for x, y in zip(jax.tree_util.tree_leaves(a), jax.tree_util.tree_leaves(b)))

    base = solved("")
    for key, v in (("u0_m_s", 40.0), ("mu", 0.3), ("omega_hz", 3.0), ("theta0_deg", 4.0), ("k_omega", 0.2)):
        data = {"rotor": {"rpm": 750.0}, "flow": {key: v}}
        assert f"flow.{key}" in rotor_unused_keys(data), key
        assert same(solved(f"{key} = {v}\n"), base), key  # what the note says: nothing changes
    dryden = '[gust]\nspectrum = "dryden"\nsigma_m_s = 1.0\nlength_scale_m = 100.0\n'
    assert "flow.u0_m_s" not in rotor_unused_keys({"rotor": {}, "flow": {"u0_m_s": 40.0},
                                                   "gust": {"spectrum": "dryden"}})
    assert not same(solved("u0_m_s = 40.0\n", dryden), solved("", dryden))  # used: not listed
    # a table of w_G: the blade meets w_G itself (aero.rotor.body_fixed_gust), u0 sets nothing
    (tmp_path / "w.txt").write_text("f_hz G\n0 1.0\n40 0.1\n", encoding="utf-8")
    table = '[gust]\nspectrum = "table"\ntable = "w.txt"\n'
    assert "flow.u0_m_s" in rotor_unused_keys({"rotor": {}, "flow": {"u0_m_s": 40.0}, "gust": {"spectrum": "table"}})
    assert same(solved("u0_m_s = 40.0\n", table), solved("", table))
    assert set(rotor_unused_keys({"rotor": {"sigma_m_s": 0.5, "length_scale_m": 30.0}})) == {
        "rotor.sigma_m_s", "rotor.length_scale_m"}
    assert rotor_unused_keys({"rotor": {"sigma_m_s": 0.5, "turbulence": "rotational"}}) == {}
    assert rotor_unused_keys({"flow": {"mu": 0.3, "u0_m_s": 20.0}}) == {}


_STALL = ('[onera]\nmodel = "stall"\nalpha_stall_deg = 12.0\npost_stall_slope_per_rad = -1.0\nstall_r0 = 0.3\n'
          '[run]\nmethods = ["onera-mc"]\n')


def test_an_onera_model_stall_table_is_the_stall_model_of_the_entry_points(tmp_path):
    """[onera] model = "stall" is read into the OneraStall that ``variance --stall`` and
    the API take: the break point in rad, the named set with the file's override, the
    case's linear part; variance_options hands it to the method."""
    import math

    from jaxblade.aero.stall import COEFFICIENT_SETS
    from jaxblade.casefile import stall_of, variance_options

    p = tmp_path / "stall.toml"
    p.write_text(_STALL)
    data = load_case(p, figure=False)
    c = to_case(data)
    st = stall_of(data, c.onera)
    assert float(st.lift.curve.alpha_s) == pytest.approx(math.radians(12.0), rel=1e-15)
    assert float(st.lift.curve.slope_post) == -1.0 and st.moment is None and st.onera == c.onera
    k = st.lift.coefficients
    assert float(k.r0) == 0.3 and float(k.e2) == COEFFICIENT_SETS["quoted-naca0012-lift"]["e2"]
    assert variance_options("onera-mc", data["run"], u_eta=False, stall=st)[1]["stall"] is st
    p.write_text("[flow]\nmu = 0.2\n")
    assert stall_of(load_case(p, figure=False), c.onera) is None  # model = "linear", the default


@pytest.mark.parametrize("text,key", [
    ('[onera]\nalpha_stall_deg = 12.0\n', "onera.alpha_stall_deg"),  # a stall key with the linear model
    ('[onera]\nmodel = "linear"\nstall_r0 = 0.3\n', "onera.stall_r0"),
    ('[onera]\nmodel = "stall"\npost_stall_slope_per_rad = 0.0\n', "onera.alpha_stall_deg"),  # break point missing
    (_STALL.replace('"onera-mc"', '"onera-mc", "onera-exact"'), "run.methods"),  # a linear method
    ('[onera]\nmodel = "dynamic"\n', "onera.model"),
    (_STALL.replace("12.0", "95.0"), "onera.alpha_stall_deg"),
    (_STALL.replace("stall_r0 = 0.3", "stall_r0 = 0.0"), "onera.stall_r0"),
])
def test_a_stall_key_that_does_not_apply_is_refused_by_name(tmp_path, text, key):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(CaseFileError, match=key.replace(".", r"\.")):
        load_case(p, figure=False)


@pytest.mark.slow
def test_a_stall_case_is_refused_by_the_linear_commands_and_methods(tmp_path, capsys):
    """Every entry point that cannot take the stall model says so by name, before any
    compile: the linear analyses of the case file, and a linear variance method."""
    from jaxblade.cli.main import main

    p = tmp_path / "stall.toml"
    p.write_text(_STALL)
    for argv in (["flutter", "--case", str(p)], ["lift", "--case", str(p)],
                 ["variance", "--case", str(p), "--method", "onera-exact"],
                 ["variance", "--case", str(p)]):  # onera-mc at the default dt 1/800 s: h_tau 0.79
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert ("onera.model" in err or "no stall model for onera-exact" in err or "h_tau" in err), (argv, err)


# the break point 12 deg, slope -1/rad beyond, as a table whose points hold the kinks
# (a0 = 5.9/rad, the case's: its linear part), alpha in deg as the file states it
_TABLE_DEG = [-30.0, -12.0, 0.0, 12.0, 30.0]
_TABLE_CL = [5.9 * math.radians(a) if abs(a) <= 12.0 else math.copysign(
    5.9 * math.radians(12.0) - 1.0 * math.radians(abs(a) - 12.0), a) for a in _TABLE_DEG]
_STALL_TABLE = ('[onera]\nmodel = "stall"\nlift_table_alpha_deg = ' + str(_TABLE_DEG) + '\nlift_table_cl = '
                + str(_TABLE_CL) + '\n[run]\nmethods = ["onera-mc"]\n')


def test_a_stall_table_names_the_static_curves_as_tables(tmp_path):
    """lift_table_alpha_deg / lift_table_cl (deg in the file, rad inside) are read into a
    StallTable, a moment table with its five coefficients into the moment part, and
    the echo (``stall_table``) loads back to the same model."""
    from jaxblade.casefile import stall_of, stall_table
    from jaxblade.params import StallTable

    p = tmp_path / "table.toml"
    moment = ('moment_table_alpha_deg = [-30.0, 0.0, 30.0]\nmoment_table_cm = [0.0, 0.0, 0.0]\n'
              'moment_r0 = 0.2\nmoment_r2 = 0.1\nmoment_a0 = 0.25\nmoment_a2 = 0.1\nmoment_e2 = 0.0\n')
    p.write_text(_STALL_TABLE.replace("[run]", moment + "[run]"))
    data = load_case(p, figure=False)
    c = to_case(data)
    st = stall_of(data, c.onera)
    assert isinstance(st.lift.curve, StallTable)
    np.testing.assert_allclose(st.lift.curve.alpha, np.radians(_TABLE_DEG), rtol=1e-15)
    np.testing.assert_array_equal(st.lift.curve.c, _TABLE_CL)
    assert float(st.moment.coefficients.r0) == 0.2 and isinstance(st.moment.curve, StallTable)
    echo = stall_table(st)
    q = tmp_path / "echo.toml"
    lines = "\n".join(f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"' for k, v in echo.items())
    q.write_text("[onera]\n" + lines + "\n")
    back = stall_of(load_case(q, figure=False), c.onera)
    np.testing.assert_allclose(back.lift.curve.alpha, st.lift.curve.alpha, rtol=1e-15)
    np.testing.assert_array_equal(back.lift.curve.c, st.lift.curve.c)
    assert float(back.moment.coefficients.a0) == 0.25


@pytest.mark.parametrize("text,key", [
    (_STALL_TABLE.replace("[run]", "alpha_stall_deg = 12.0\n[run]"), "onera.alpha_stall_deg"),  # both curves
    (_STALL_TABLE.replace("lift_table_cl", "moment_r0 = 0.2\nlift_table_cl"), "onera.moment_r0"),  # no moment table
    (_STALL_TABLE.replace("lift_table_cl = [", "lift_table_cl = [0.0, "), "onera.lift_table_cl"),  # lengths
    (_STALL_TABLE.replace("-12.0, 0.0", "0.0, -12.0"), "onera.lift_table_alpha_deg"),  # not increasing
    (_STALL_TABLE.replace("lift_table_cl = [", "lift_table_cl = [nan, "), "onera.lift_table_cl"),  # not finite
    (_STALL_TABLE.replace("lift_table_alpha_deg = [", "lift_table_alpha_deg = [-190.0, "),
     "onera.lift_table_alpha_deg"),
    (_STALL_TABLE.replace("lift_table_cl", "moment_table_cm = [0.0, 0.0]\nlift_table_cl"),
     "onera.moment_table_alpha_deg"),  # a moment table without its angles
])
def test_a_bad_stall_table_is_refused_by_its_key(tmp_path, text, key):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(CaseFileError, match=key.replace(".", r"\.")):
        load_case(p, figure=False)


def test_a_stall_table_whose_linear_part_is_not_the_models_is_refused_by_its_key(tmp_path):
    """The table's slope at alpha = 0 must be the linear element's a0 (else dC != 0
    below stall): refused naming lift_table_cl (the model's check, in the file's key)."""
    from jaxblade.casefile import stall_of

    p = tmp_path / "slope.toml"
    p.write_text(_STALL_TABLE)
    data = load_case(p, figure=False)
    c = to_case(data)
    with pytest.raises(CaseFileError, match=r"onera\.lift_table_cl.*slope"):
        stall_of(data, dataclasses.replace(c.onera, a0=6.2))

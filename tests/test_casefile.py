"""Case files: the packaged ones parse; a broken one names the key and the file."""

import pytest

from jaxblade.casefile import CaseFileError, load_case, paper_case_paths, parse_case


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

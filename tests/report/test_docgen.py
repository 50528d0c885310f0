"""docs/guide.md: its generated parts (case-file, command-line and JSON-key references)
are those the code gives now, and its Python snippets run."""

import re
from pathlib import Path

import pytest

from jaxblade.report import docgen

GUIDE = Path(__file__).resolve().parents[2] / "docs" / "guide.md"


def test_the_guide_generated_parts_are_current():
    text = GUIDE.read_text(encoding="utf-8")
    for name in docgen.PARTS:
        assert f"<!-- BEGIN GENERATED: {name} -->" in text and f"<!-- END GENERATED: {name} -->" in text
    assert docgen.regenerate(text) == text, "stale: run python -m jaxblade.report.docgen"
    assert docgen.main(["--check"]) == 0


def test_the_readme_layout_is_every_module_in_pipeline_order():
    """README.md's layout block is the package as it is now: every module file, one line,
    its docstring's first sentence; the subpackages in the pipeline's order."""
    readme = (GUIDE.parents[1] / "README.md").read_text(encoding="utf-8")
    assert docgen.regenerate(readme, docgen.README_PARTS) == readme, "stale: run python -m jaxblade.report.docgen"
    block = readme.split("<!-- BEGIN GENERATED: layout -->")[1].split("<!-- END GENERATED: layout -->")[0]
    pkg = GUIDE.parents[1] / "jaxblade"
    listed, sub = set(), ""
    for line in block.splitlines()[1:]:
        name = line.split()[0]
        if name.endswith("/"):
            sub = name
        else:
            listed.add((sub if line.startswith("        ") else "") + name)
    on_disk = {str(p.relative_to(pkg)) for p in pkg.rglob("*.py")}
    assert listed == on_disk, (on_disk - listed, listed - on_disk)
    subs = [ln.split()[0][:-1] for ln in block.splitlines() if ln.strip().endswith("/") and ln.startswith("      ")
            and not ln.startswith("        ")]
    assert subs[:3] == ["structure", "aero", "turbulence"] and subs[-3:] == ["cli", "report", "plots"]


def test_the_references_cover_every_key_and_option():
    from jaxblade.casefile import SCHEMA
    from jaxblade.cli.main import build_parser

    cf = docgen.casefile_reference()
    for section, spec in SCHEMA.items():
        assert f"**[{section}]**" in cf and all(f"| `{k}` |" in cf for k in spec)
    cli = docgen.cli_reference()
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for name, p in sub.choices.items():
        assert f"**jaxblade {name}**" in cli
        assert all(f"`{s}`" in cli for a in p._actions if a.dest != "help" for s in a.option_strings)


#: the case file's suffix rule, written out (issue 30): a second unit token divides, N m^2 a product
SUFFIX_RULE = {"_m": "m", "_s": "s", "_hz": "Hz", "_deg": "deg", "_m_s": "m/s", "_rad_s": "rad/s",
               "_m_s2": "m/s^2", "_kg_m": "kg/m", "_kg_m3": "kg/m^3", "_N_m2": "N m^2", "_N_m_rad": "N m/rad",
               "_deg2_hz": "deg^2/Hz", "_per_rad": "1/rad"}


def test_the_unit_column_follows_each_keys_suffix():
    """Every case-file key's unit in the guide is the one its own suffix says (the longest
    suffix of the rule), or for the few whose name cannot say it, the one named beside
    them; a number with neither is dimensionless ("-"); required keys are marked."""
    from jaxblade.casefile import KEY_UNITS, REQUIRED, SCHEMA

    text = GUIDE.read_text(encoding="utf-8")
    block = text.split("<!-- BEGIN GENERATED: casefile -->")[1].split("<!-- END GENERATED: casefile -->")[0]
    tables = dict(re.findall(r"\*\*\[(\w+)\]\*\*\n\n(.*?)(?:\n\n|\Z)", block, re.S))
    assert set(tables) == set(SCHEMA)
    for section, spec in SCHEMA.items():
        rows = {r.split("|")[1].strip().strip("`"): [c.strip() for c in r.split("|")[1:-1]]
                for r in tables[section].splitlines()[2:]}
        for key, s in spec.items():
            suffixes = [x for x in SUFFIX_RULE if key.endswith(x)]
            want = (KEY_UNITS[key] if key in KEY_UNITS else SUFFIX_RULE[max(suffixes, key=len)] if suffixes
                    else "-" if s.kind in ("float", "floats", "pair", "two") else "")
            assert rows[key][4] == want, (section, key, rows[key])
            assert rows[key][3].startswith("**required**") == (key in REQUIRED.get(section, {})), (section, key)
    for key, unit in [("mass_kg_m", "kg/m"), ("root_spring_N_m_rad", "N m/rad"), ("psd_deg2_hz", "deg^2/Hz"),
                      ("gravity_m_s2", "m/s^2"), ("EI_N_m2", "N m^2")]:  # issue 30's examples
        assert f"| `{key}` |" in block and any(r.startswith(f"| `{key}` |") and r.endswith(f"| {unit} |")
                                              for r in block.splitlines())


def test_a_stale_guide_is_caught(tmp_path):
    text = GUIDE.read_text(encoding="utf-8")
    stale = tmp_path / "guide.md"
    stale.write_text(text.replace("| `u0_m_s` |", "| `u0_old` |", 1), encoding="utf-8")
    assert docgen.main(["--check", "--guide", str(stale)]) == 1
    assert docgen.main(["--guide", str(stale)]) == 0 and stale.read_text(encoding="utf-8") == text


@pytest.mark.slow
def test_the_guide_python_snippets_run(capsys):
    """Over 60 s on 2 cores: the guide's snippets as printed, at the sizes the guide shows
    a user (smaller ones would no longer be the guide's)."""
    code = "\n".join(re.findall(r"```python\n(.*?)```", GUIDE.read_text(encoding="utf-8"), re.S))
    exec(compile(code, str(GUIDE), "exec"), {})
    out = capsys.readouterr().out
    assert "Hz" in out and "mu" in out  # the modes' labels; the InputError names the parameter

"""docs/guide.md: its generated parts (case-file, command-line and JSON-key references)
are those the code gives now, and its Python snippets run."""

import re
from pathlib import Path

import pytest

from jaxblade.report import docgen

GUIDE = Path(__file__).resolve().parents[1] / "docs" / "guide.md"


def test_the_guide_generated_parts_are_current():
    text = GUIDE.read_text(encoding="utf-8")
    for name in docgen.PARTS:
        assert f"<!-- BEGIN GENERATED: {name} -->" in text and f"<!-- END GENERATED: {name} -->" in text
    assert docgen.regenerate(text) == text, "stale: run python -m jaxblade.report.docgen"
    assert docgen.main(["--check"]) == 0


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


def test_a_stale_guide_is_caught(tmp_path):
    text = GUIDE.read_text(encoding="utf-8")
    stale = tmp_path / "guide.md"
    stale.write_text(text.replace("| `u0_m_s` |", "| `u0_old` |", 1), encoding="utf-8")
    assert docgen.main(["--check", "--guide", str(stale)]) == 1
    assert docgen.main(["--guide", str(stale)]) == 0 and stale.read_text(encoding="utf-8") == text


@pytest.mark.slow
def test_the_guide_python_snippets_run(capsys):
    code = "\n".join(re.findall(r"```python\n(.*?)```", GUIDE.read_text(encoding="utf-8"), re.S))
    exec(compile(code, str(GUIDE), "exec"), {})
    out = capsys.readouterr().out
    assert "Hz" in out and "mu" in out  # the modes' labels; the InputError names the parameter

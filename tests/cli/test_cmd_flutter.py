"""``jaxblade flutter`` (jaxblade/cli/cmd_flutter.py): what its text and JSON say of
the blade run. The flutter search itself: tests/analysis/test_flutter.py."""

from __future__ import annotations

import json
import os

import pytest

from jaxblade.cli.main import main

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@pytest.mark.slow
@pytest.mark.parametrize("argv, side", [
    # the Goland wing: the centroid 0.18 m aft of the elastic axis (examples/goland_wing.toml), read
    # from the file whatever --centroid's default says
    (["--case", os.path.join(ROOT, "examples", "goland_wing.toml"), "--u-max", "250"], "aft"),
    (["--centroid", "aft", "--u-max", "40"], "aft"),
    (["--centroid", "ahead", "--u-max", "40"], "ahead"),
])
def test_centroid_is_where_the_blade_run_has_it(capsys, argv, side):
    rc = main(["flutter", "--model", "classical", "--n-flap", "2", "--n-torsion", "1", "--grid", "8", *argv,
               "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["centroid"] == side
    if d["flutter_speed_m_s"] is not None:  # the text says the same
        assert main(["flutter", "--model", "classical", "--n-flap", "2", "--n-torsion", "1", "--grid", "8",
                     *argv]) == 0
        assert f"centroid {side})" in capsys.readouterr().out

"""``python -m runtime.simscore.auto_route_bench``: both routes of a map driven, the figures
in its JSON, and bad arguments as one line (the figures themselves are the bench's to print)."""

from __future__ import annotations

import json

import pytest

from runtime.simscore.auto_route_bench import main


@pytest.mark.slow
def test_the_bench_drives_both_routes_of_a_map(capsys):
    assert main(["--maps", "warehouse", "--seeds", "900", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    ours, bare = res["maps"]["warehouse"]["ours"], res["maps"]["warehouse"]["bare-radius"]
    assert ours["runs"] == bare["runs"] == 1
    # ours keeps its margin beyond the 0.17 m radius; the baseline only the radius
    assert ours["leg_clearance_min_m"] >= 0.17 + 0.15 > bare["leg_clearance_min_m"] >= 0.17
    assert ours["completed"] == 1  # the seed the route builder was checked on


@pytest.mark.parametrize("argv", [["--maps", "nowhere"], ["--seeds", "x"], ["--maps", ","]])
def test_bad_arguments(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err

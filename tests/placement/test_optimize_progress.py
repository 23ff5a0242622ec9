"""The phases before an optimizer starts show progress too (candidates, visibility), and the
visibility precompute in blocks gives exactly the one-call result."""

from __future__ import annotations

import numpy as np

from placement.candidates import candidate_poses
from placement.cli import main
from placement.ecs import BUNDLED_DIR as ECS_DIR
from placement.problem import PlacementProblem
from placement.site import load_site

ECS = ECS_DIR / "site.yaml"


def test_optimize_reports_the_candidate_and_visibility_phases(tmp_path, capsys, monkeypatch):
    from placement import candidates

    # the candidates phase speaks only once it has run 2 s (a big real map); here at once
    monkeypatch.setattr(candidates, "PHASE_QUIET_S", 0.0)
    out = tmp_path / "gh.yaml"
    rc = main(["optimize", str(ECS), "-a", "gh", "-k", "4", "--sample", "0.05", "-o", str(out)])
    assert rc == 0
    err = capsys.readouterr().err.splitlines()
    cand = [ln for ln in err if ln.startswith("wall-edge candidates on ")]
    vis = [ln for ln in err if ln.startswith("visibility of ")]
    assert cand and "100.0%" in cand[-1]
    assert vis and "100.0%" in vis[-1]
    # in order: candidates, then visibility, then the optimizer's own progress
    first = {k: next(i for i, ln in enumerate(err) if ln.startswith(k)) for k in
             ("wall-edge", "visibility", "gh k=4")}  # fmt: skip
    assert first["wall-edge"] < first["visibility"] < first["gh k=4"]
    assert main(["optimize", str(ECS), "-a", "gh", "-k", "4", "--sample", "0.05", "-q",
                 "-o", str(out)]) == 0  # fmt: skip
    assert capsys.readouterr().err == ""


def test_visibility_in_blocks_equals_one_batch():
    site = load_site(ECS)
    poses = candidate_poses(site.map, 0.05)
    calls = []
    blocks = PlacementProblem.from_site(
        site, candidates=poses, progress=lambda done, total: calls.append(done)
    )
    whole = PlacementProblem.from_site(site, candidates=poses)
    assert calls[-1] == len(poses) and calls == sorted(calls) and len(calls) == 20
    np.testing.assert_array_equal(blocks.vis_indptr, whole.vis_indptr)
    np.testing.assert_array_equal(blocks.vis_cells, whole.vis_cells)

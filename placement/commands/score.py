"""``robot-place score``: score a placement file with one or all scorers (eq. 3.15, §6.2)."""

from __future__ import annotations

from placement.commands._common import add_subparser

EPILOG = """scorers: set (g' of eq. 3.15, patches = same set of markers), thesis-count (the thesis's
labelling by overlap count), adjacent (waypoint patch + adjacent patches, §6.2), max-patch
(largest patch, §6.2), ekf (the default filter's expected position sigma along the route, m;
also ekf-max, ekf-waypoints, ekf-fail), and any registered plug-in (e.g. sim).  'all' = the
four patch scorers and ekf (the others only by name: a simulation scorer takes minutes).
Lower is better.

examples:
  robot-place score cd.yaml                        # bundled ECS placement, the 'set' scorer
  robot-place score my.yaml --scorer all --json
  robot-place score gh.yaml --scorer ekf
"""


def register(subparsers) -> None:
    p = add_subparser(subparsers, "score", "score a placement (lower is better)", EPILOG)
    p.add_argument("placement", help="placement YAML (a path, or a bundled name like cd.yaml)")
    p.add_argument("--scorer", default="set", help="scorer name, or 'all' (default: set)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def score_placement(placement, names: list[str]) -> dict[str, float]:

    from placement.problem import make_problem
    from placement.scoring import get_scorer

    # No snapping here: placement.visibility puts every marker on its cell centre itself.
    poses = placement.poses()
    problem = make_problem(placement.site, poses)
    idx = list(range(len(poses)))
    return {n: float(get_scorer(n).score(problem, idx)) for n in names}


def run(args) -> int:
    from placement.commands._common import check_scorer, print_json
    from placement.placement_file import load_placement

    names = check_scorer(args.scorer, allow_all=True)
    placement = load_placement(args.placement)
    scores = score_placement(placement, names)
    prov = placement.provenance or {}
    if args.json:
        print_json(
            {
                "placement": str(placement.path),
                "site": placement.site.name,
                "markers": len(placement.markers),
                "scores": scores,
                "provenance": {"score": prov.get("score"), "scorer": prov.get("scorer")},
            }
        )
        return 0
    print(f"{placement.path}: {len(placement.markers)} markers on {placement.site.name}")
    for n, v in scores.items():
        note = ""
        if prov.get("scorer") == n and prov.get("score") is not None:
            same = abs(float(prov["score"]) - v) <= 1e-6 * max(1.0, abs(v))
            note = "  (= recorded score)" if same else f"  (recorded: {prov['score']:.6g})"
        print(f"  {n:>14}: {v:.6g}{note}")
    return 0

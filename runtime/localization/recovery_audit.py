"""When does augmented-MCL recovery inject?  Replay recordings through a filter and count.

    python -m runtime.localization.recovery_audit REC.mcap [REC.mcap ...] --filter amcl-recovery

For each recording (simulated, with ground truth) the filter replays the recorded calls, as
``robot-replay`` does, and every marker update reports how many random particles it injected
and the estimate's true error after it.  On a route the filter tracks, the injections should be
none (docs/localization.md, "amcl-recovery").
"""

from __future__ import annotations

import json
import math
import statistics
import sys


def audit(path: str, config: str = "amcl-recovery", seed: int | None = None) -> dict:
    """Injections and true errors of ``config`` replayed over the recording at ``path``."""
    from runtime.localization import make_filter
    from runtime.localization.sighting import Observation, camera_views
    from runtime.replay.inputs import Bump, Observe, Predict, load_inputs, truth_at

    inp = load_inputs(path)
    seed = inp.seed if seed is None else seed
    flt = make_filter(config, inp.site, inp.placement.markers, seed=seed)
    flt.reset(inp.start_pose)
    views = camera_views(inp.rig)
    updates, injecting, injected, errors, at_injection = 0, 0, 0, [], []
    for s in inp.steps:
        if isinstance(s, Predict):
            flt.predict(s.d_lin, s.d_ang, angle_source=s.source)
        elif isinstance(s, Bump):
            injected += flt.update_bump(s.left, s.right).injected
        elif isinstance(s, Observe) and s.cameras:
            ids = tuple(s.ids) if s.ids else None
            obs = Observation(tuple(s.sightings), tuple(s.cameras), views, ids_only=ids)
            info = flt.update(obs)
            updates += 1
            truth = truth_at(inp.truth, s.t)
            if truth is None:
                continue
            e = flt.estimate()
            err = math.hypot(e.mean[0] - truth[0], e.mean[1] - truth[1])
            errors.append(err)
            if info.injected:
                injecting += 1
                injected += info.injected
                at_injection.append(round(err, 3))
    return {
        "recording": str(path),
        "filter": config if isinstance(config, str) else "custom",
        "marker_updates": updates,
        "injecting_updates": injecting,
        "injected_particles": injected,
        "error_median_m": round(statistics.median(errors), 3) if errors else None,
        "error_max_m": round(max(errors), 3) if errors else None,
        "error_at_injections_m": at_injection,
    }


def main(argv: list[str] | None = None) -> int:
    from plumbing.cli_parser import OneLineParser
    from plumbing.errors import InputError

    p = OneLineParser(
        prog="python -m runtime.localization.recovery_audit",
        description=__doc__.split("\n")[0],
        epilog="example: python -m runtime.localization.recovery_audit "
        "recordings/sample/ecs-cd-s0.mcap --filter amcl-recovery --json",
    )
    p.add_argument("recordings", nargs="+", help="robot-run recordings (.mcap or bag folder)")
    p.add_argument("--filter", default="amcl-recovery", help="filter config name or YAML")
    p.add_argument("--json", action="store_true", help="print JSON")
    args = p.parse_args(argv)
    try:
        rows = [audit(r, args.filter) for r in args.recordings]
    except InputError as err:
        print(err, file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    for r in rows:
        print(
            f"{r['recording']}: {r['filter']}: {r['injected_particles']} particles injected in "
            f"{r['injecting_updates']} of {r['marker_updates']} updates; true error median "
            f"{r['error_median_m']} m, max {r['error_max_m']} m; at injections "
            f"{r['error_at_injections_m']}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``robot-sim drift``: dead-reckoning drift of the simulator's error model vs thesis Table E.1."""

from __future__ import annotations

import argparse
import json
import sys

EPILOG = """examples:
  robot-sim drift                  # 5 seeds on the ECS route, table to stdout
  robot-sim drift --seeds 10 --json
  robot-sim drift --config sim.yaml --site my_site.yaml
"""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "drift",
        help="measure dead-reckoning drift (Create distance + gyro heading) vs Table E.1",
        description="Drive the route by dead reckoning on the simulated sensors; report the "
        "truth error at each waypoint (median over seeds) next to thesis Table E.1, run 1.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--seeds", type=int, default=5, help="number of seeds (runs)")
    p.add_argument("--site", help="site YAML (default: the bundled ECS site)")
    p.add_argument("--config", help="simulator YAML (SimConfig)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from plumbing.errors import InputError
    from runtime.sim.config import load_sim_config
    from runtime.sim.drift import drift_run, summarize

    if not 1 <= args.seeds <= 200:
        raise InputError("--seeds", f"must be in [1, 200], got {args.seeds}")
    cfg = load_sim_config(args.config)
    if args.site:
        from placement.site import load_site

        site = load_site(args.site)
    else:
        from runtime.sim.default_world import default_site_and_placement

        site, _, _ = default_site_and_placement()
    runs = []
    for s in range(args.seeds):
        print(f"drift: run {s + 1}/{args.seeds}", file=sys.stderr, flush=True)
        runs.append(drift_run(site, cfg, s))
    res = summarize(runs)
    if args.json:
        print(json.dumps(res, indent=1))
        return 0
    thesis = res["thesis_table_e1_run1_m"]
    print("waypoint  travelled_m  median_err_m  min_m  max_m  thesis_E1_run1_m")
    for i in range(res["waypoints"]):
        t = f"{thesis[i]:.2f}" if i < len(thesis) else "-"
        print(
            f"{i + 1:8d}  {res['travelled_m'][i]:11.1f}  {res['median_error_m'][i]:12.2f}  "
            f"{res['min_error_m'][i]:5.2f}  {res['max_error_m'][i]:5.2f}  {t:>16}"
        )
    return 0

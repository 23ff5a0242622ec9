"""Does this code make an experiment's cached runs?  A sample of them made again and compared.

    python -m runtime.compare.cache_check DIR [--fast 6] [--robot-run 2] [--seed 0] [--json]

A run cache (:mod:`runtime.compare.run_cache`) holds rows made by the code its fingerprint
names.  A commit that changes how fast a run goes but not what it does changes the code
fingerprint all the same, and the cache counts as stale.  This command gives the evidence the
fingerprint cannot: it draws ``--fast`` cached fast runs and ``--robot-run`` cached robot-runs
for each (site, filter) of the cache at ``DIR/runs`` (the output folder of ``robot-place
experiment``), makes each again with this checkout's code (the placement from
``DIR/placements``, the route as long as the cached run's), and compares every field of the
run row: the outcome, the bumps and legs, and each waypoint's error.

Exit status: 0 when every run is made again identically, 1 when one differs (each named),
2 for bad input (one line naming the file).  ``--json`` prints the result for programs.
"""

from __future__ import annotations

import json
import random
import sys
import tempfile
from pathlib import Path

from plumbing.cli_parser import OneLineParser
from plumbing.errors import InputError

ENGINES = ("fast", "robot-run")
MAX_ENTRIES = 200_000  # cache files listed at most (an experiment holds a few thousand)


def _tasks(cache_root: Path):
    """Every cached run's task, from the layout ``<engine>/<site>/<filter>/<label>-<key>/sN``."""
    from runtime.compare.run_cache import Task

    out = []
    for n, path in enumerate(sorted(cache_root.glob("*/*/*/*/s*.json"))):
        if n >= MAX_ENTRIES:
            raise InputError(cache_root, f"more than {MAX_ENTRIES} cached runs")
        engine, site, filt, folder = path.relative_to(cache_root).parts[:4]
        label, _, key = folder.rpartition("-")
        seed = path.stem[1:]
        if (
            engine not in ENGINES
            or not label
            or not (seed.isascii() and seed.isdigit())
            or str(int(seed)) != seed
        ):
            continue  # not a run entry (the cache writes s<seed> with no leading zero)
        out.append(Task(engine, site, label, key, filt, int(seed)))
    return out


def _sample(tasks, per_stratum: dict[str, int], seed: int):
    by: dict[tuple, list] = {}
    for t in tasks:
        by.setdefault((t.engine, t.site, t.filter), []).append(t)
    rng = random.Random(seed)
    out = []
    for k in sorted(by):
        n = per_stratum.get(k[0], 0)
        out += rng.sample(by[k], min(n, len(by[k])))
    return out


def _comparable(row: dict) -> dict:
    """The fields a cache keeps of a run row, as it keeps them."""
    from runtime.compare.run_cache import RunRow

    return RunRow.model_validate(row).model_dump()


def _remake(task, pl, n_waypoints: int, scratch: Path) -> dict:
    from runtime.compare.study_runs import RunContext, _robot_run
    from runtime.simscore.runs import markers_tuple, run_batch

    limit = n_waypoints if n_waypoints < len(pl.site.waypoints) else None
    if task.engine == "fast":
        opts = {"route_limit": limit} if limit else {}
        (row,) = run_batch(pl.site, markers_tuple(pl.markers), [task.seed], task.filter, opts)
        return row
    ctx = RunContext(
        cache=None,
        sites={},
        placements={(task.site, task.placement): pl},
        fingerprints={},
        waypoints=limit,
        scratch=scratch,
    )
    row, _, _, note, _ = _robot_run(ctx, task)
    if row is None:
        raise RuntimeError(note or "robot-run made no recording")
    return row


def check(out_dir: str | Path, fast: int = 6, robot_run: int = 2, seed: int = 0, say=None) -> dict:
    """Make a sample of ``out_dir``'s cached runs again and compare them (module doc)."""
    from placement.placement_file import load_placement
    from runtime.compare.fingerprint import code_hash
    from runtime.compare.outcomes import marker_key
    from runtime.compare.run_cache import RunCache

    out_dir = Path(out_dir)
    cache_root = out_dir / "runs"
    if not cache_root.is_dir():
        raise InputError(out_dir, "no run cache here (no runs/ folder)")
    cache = RunCache(cache_root)
    picked = _sample(_tasks(cache_root), {"fast": fast, "robot-run": robot_run}, seed)
    from runtime.compare.json_command import shown_path

    result: dict = {
        "dir": shown_path(out_dir),
        "code_now": code_hash(),
        "cached_code": {},
        "engines": {e: {"checked": 0, "identical": 0, "different": []} for e in ENGINES},
    }
    # Every sampled entry and its placement is read and checked first, so that bad input ends
    # the command before any run is made.
    placements: dict = {}
    entries = []
    for task in picked:
        cached = cache.read(task, {"code": "", "config": ""})
        if cached is None:  # listed, but not a file that can be read (a dangling link)
            raise InputError(cache.path(task), "not a readable cache file")
        code = cached.fingerprint["code"]
        result["cached_code"][code] = result["cached_code"].get(code, 0) + 1
        where = (task.site, task.placement)
        path = out_dir / "placements" / task.site / f"{task.placement}.yaml"
        if where not in placements:
            if not path.is_file():
                raise InputError(path, "the cached run's placement file is missing")
            placements[where] = load_placement(path)
        if marker_key(placements[where].markers) != task.marker_key:
            raise InputError(
                path, f"its markers are not the cached runs' (key {task.marker_key})", "markers"
            )
        entries.append((task, cached))
    with tempfile.TemporaryDirectory(prefix="cache-check-") as scratch:
        for i, (task, cached) in enumerate(entries, 1):
            pl = placements[(task.site, task.placement)]
            try:
                row = _remake(task, pl, cached.row["n_waypoints"], Path(scratch))
                same, why = _comparable(row) == _comparable(cached.row), ""
            except InputError:
                raise
            except Exception as err:  # noqa: BLE001 - a run that cannot be made again differs
                text = str(err).splitlines()[0][:200] if str(err) else ""
                same, why = False, f" ({type(err).__name__}: {text})"
            r = result["engines"][task.engine]
            r["checked"] += 1
            if same:
                r["identical"] += 1
            else:
                r["different"].append(str(task.relpath()) + why)
            if say is not None:
                what = "identical" if same else "DIFFERENT" + why
                say(f"{i}/{len(entries)} {task.relpath()}: {what}")
    result["all_identical"] = all(not r["different"] for r in result["engines"].values())
    return result


def main(argv: list[str] | None = None) -> int:
    from runtime.compare.json_command import say

    p = OneLineParser(
        prog="python -m runtime.compare.cache_check",
        description="Make a sample of an experiment's cached runs again with this code and "
        "compare them with the cache, field for field.",
        epilog="example: python -m runtime.compare.cache_check recordings/two-sites "
        "--fast 6 --robot-run 2",
    )
    p.add_argument("dir", help="the experiment's output folder (robot-place experiment -o)")
    p.add_argument("--fast", type=int, default=6, help="fast runs per (site, filter)")
    p.add_argument("--robot-run", type=int, default=2, help="robot-runs per (site, filter)")
    p.add_argument("--seed", type=int, default=0, help="seed of the sample")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    args = p.parse_args(argv)
    try:
        for name, n in (("fast", args.fast), ("robot_run", args.robot_run)):
            if n < 0:
                raise InputError("<arg>", f"must be >= 0, got {n}", name.replace("_", "-"))
        res = check(args.dir, args.fast, args.robot_run, args.seed, None if args.json else say)
    except InputError as err:
        print(err, file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        codes = ", ".join(f"{c} ({n})" for c, n in res["cached_code"].items()) or "none"
        print(f"cached runs made by code {codes}; this code is {res['code_now']}")
        for e, r in res["engines"].items():
            print(f"  {e}: {r['identical']} of {r['checked']} made again identically")
            for d in r["different"]:
                print(f"    different: {d}")
    return 0 if res["all_identical"] else 1


if __name__ == "__main__":
    raise SystemExit(main())

"""A declared placement experiment over several sites, filters and engines, run in pieces:
``robot-place experiment --design [two-sites|FILE]``.

1. the design (:mod:`.study_design`): sites with k fixed per site, placements, filters,
   engines, paired seeds, the held-out test, the scorers;
2. the plan, printed first: runs per engine and phase, how many the cache holds, and the wall
   time of the rest estimated from measured runs (the cache's own, else the design's figures);
   ``dry_run`` stops here;
3. the sites and placements, built by library calls into the report folder, and every
   placement's scores (:mod:`.study_placements`);
4. the main runs: every (engine, site, placement, filter, seed), each cached as it finishes
   (:mod:`.run_cache`, :mod:`.study_runs`);
5. the held-out test: the best cheap scorer (the one whose placements' scores correlate best
   with the mean waypoint error in the main runs) and its lowest-scoring placement per site,
   against uniform on fresh seeds; the choice is kept in ``held_out.json``;
6. the report (:mod:`.study_report`) from whatever the cache holds, saying what is missing.

Cached runs made by other code or settings are refused (``rerun_stale`` makes them again);
the report leaves them out and counts them.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

from plumbing.atomic import atomic_write_text
from plumbing.errors import InputError
from runtime.compare.options import StudyOptions
from runtime.compare.run_cache import RunCache, Task
from runtime.compare.study_design import Design, load_design, split_placement
from runtime.compare.study_tasks import Census, held_out_tasks, main_tasks

Say = Callable[[str], None]


# --- the plan --------------------------------------------------------------------------------
def _estimate(d: Design, census: Census, todo: list[Task], jobs: int, waypoints, n_wp: dict):
    """Wall seconds of ``todo`` at ``jobs`` at a time: per (engine, site), the median wall time
    of its valid cached runs, else the design's figure (scaled to a --waypoints route)."""
    from statistics import median

    measured: dict = {}
    for t, c in census.valid.items():
        measured.setdefault((t.engine, t.site), []).append(c.cost["wall_s"])
    per: dict = {}
    for t in todo:
        k = (t.engine, t.site)
        if k not in per:
            if measured.get(k):
                per[k] = (median(measured[k]), "measured")
            else:
                v = d.estimate_s.get(t.engine, {}).get(t.site)
                if v is not None and waypoints and n_wp.get(t.site):
                    v *= min(1.0, (waypoints - 1) / max(1, n_wp[t.site] - 1))
                per[k] = (v, "design")
    total: dict = {}
    for t in todo:
        v = per[(t.engine, t.site)][0]
        total[t.engine] = total.get(t.engine, 0.0) + (math.nan if v is None else v)
    return {e: s / max(1, jobs) for e, s in total.items()}, per


OPT_RUN_S = 60.0  # one CD run with the set scorer, k=24, on the ACES site (measured: 56 s)


def _build_estimate(d: Design, unbuilt: list[str], jobs: int) -> float:
    """Rough wall seconds to build and score the unbuilt placements: CD/HC/SA runs at
    :data:`OPT_RUN_S` each, the hill climb's and the sim score's fast runs at the design's
    per-run figure, ``jobs`` at a time."""
    total = 0.0
    for item in unbuilt:
        site, lab = item.split("/", 1)
        fast = d.estimate_s.get("fast", {}).get(site, 10.0)
        alg, scorer = split_placement(lab)
        if alg in ("cd", "hc", "sa"):  # the ekf scorer's CD run took 0.4 s there
            total += d.optimizer_runs * (2.0 if scorer.startswith("ekf") else OPT_RUN_S)
        elif alg == "hc-sim":
            total += d.hc_sim.evaluations * d.hc_sim.runs * fast / max(1, jobs)
        if "sim" in d.scorers:
            total += d.sim.runs * fast / max(1, jobs)
    return total


def _plan_text(d, opts, census_main, census_ho, est, per, unbuilt, held_note) -> str:
    L = [f"plan ({opts.output}, {opts.jobs} jobs, phase {opts.phase}):"]
    for phase, cen in (("main", census_main), ("held-out", census_ho)):
        if cen is None:
            continue
        for e in d.engines:
            n = sum(1 for t in cen.valid if t.engine == e)
            st = sum(1 for t in cen.stale if t.engine == e)
            mi = sum(1 for t in cen.missing if t.engine == e)
            L.append(
                f"  {phase:<8} {e:<9} {n + st + mi:>4} runs: {n} cached, {mi} to run"
                + (f", {st} stale" if st else "")
            )
    if held_note:
        L.append(f"  held-out: {held_note}")
    for (e, site), (v, src) in sorted(per.items()):
        L.append(f"  per run  {e:<9} {site}: {_f(v)} s wall ({src})")
    for e, s in est.items():
        L.append(f"  estimate {e:<9} {_f(s / 3600, 2)} h wall for its runs")
    if unbuilt:
        b = _build_estimate(d, unbuilt, opts.jobs)
        h = d.hc_sim
        L.append(
            "  placements to build: "
            + ", ".join(unbuilt)
            + (
                f" (hc-sim: {h.evaluations} evaluations x {h.runs} fast runs per site)"
                if any("hc-sim" in u for u in unbuilt)
                else ""
            )
            + f"; roughly {_f(b / 3600, 2)} h with their scores"
        )
    return "\n".join(L)


def _f(v, nd: int = 0) -> str:
    return "?" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{nd}f}"


# --- the held-out choice ----------------------------------------------------------------------
def choose_candidate(d: Design, corr: dict, scores: dict, forced: str | None) -> dict:
    """``{"scorer", "per_site": {site: label}, "note"}``: the cheap scorer among those the
    design optimized with whose ρ with the mean waypoint error is highest (lower score, lower
    error), and per site its placement with the lowest score of that scorer."""
    if forced:
        if forced not in d.placements:
            raise InputError(
                "<arg>", f"{forced!r} is not one of the design's placements", "--held-out-placement"
            )
        return {
            "scorer": split_placement(forced)[1],
            "per_site": {s: forced for s in d.sites},
            "note": f"Candidate given on the command line: `{forced}`.",
        }
    by_scorer: dict[str, list[str]] = {}
    for lab in d.placements:
        alg, sc = split_placement(lab)
        if lab not in ("none", "uniform", "hc-sim") and sc:
            by_scorer.setdefault(sc, []).append(lab)
    rhos = {}
    for sc in by_scorer:
        c = corr.get(sc, {}).get("mean_waypoint_error_m", {})
        rhos[sc] = c.get("spearman")
    ok = {s: r for s, r in rhos.items() if r is not None}
    if not ok:
        return {}
    best = max(ok, key=lambda s: ok[s])
    per_site = {}
    for site in d.sites:
        per_site[site] = min(by_scorer[best], key=lambda lab: scores[site][lab].get(best, math.inf))
    note = (
        "Best cheap scorer, by Spearman ρ with the mean waypoint error in the main runs: `"
        f"{best}` (" + ", ".join(f"{s} {_f(r, 2)}" for s, r in rhos.items()) + "); its "
        "lowest-scoring placement per site: "
        + ", ".join(f"{s}: `{lab}`" for s, lab in per_site.items())
        + "."
    )
    return {"scorer": best, "per_site": per_site, "note": note, "rhos": rhos}


# --- the study --------------------------------------------------------------------------------
def run_study(opts: StudyOptions, say: Say) -> dict:
    from runtime.compare.comparison import site_key
    from runtime.compare.fingerprint import code_hash, commit, fingerprint, run_settings
    from runtime.compare.outcomes import marker_key
    from runtime.compare.study_placements import build_placements, build_sites, score_placements
    from runtime.compare.study_runs import RunContext, run_tasks

    opts.check()
    d, design_path = load_design(opts.design)
    upd: dict = {}
    if opts.engines:
        upd["engines"] = list(opts.engines)
    if opts.seeds is not None:
        upd["seeds"] = opts.seeds
    if opts.held_out_seeds is not None:
        upd["held_out"] = d.held_out.model_copy(update={"seeds": opts.held_out_seeds})
    d = d.model_copy(update=upd)
    out = Path(opts.output)
    cache = RunCache(out / "runs")
    wp = opts.waypoints

    # sites and placements: in a dry run only what the folder already holds
    if opts.dry_run or opts.report_only:
        sites, placements = _existing(d, out)
    else:
        out.mkdir(parents=True, exist_ok=True)
        sites = build_sites(d, out, say)
        placements = build_placements(d, sites, out, say, opts.jobs, wp)
    keys = {k: marker_key(p.markers) for k, p in placements.items()}
    fps = {}
    for site_name, site in sites.items():
        sid = site_key(site)
        for e in d.engines:
            for f in set(d.filters) | set(d.held_out.filters):
                fps[(e, site_name, f)] = fingerprint(run_settings(e, f, sid, wp))
    chosen = _read_choice(out)
    forced = opts.held_out_placement
    if forced == "uniform":
        raise InputError("<arg>", "the held-out test compares a placement with uniform",
                         "--held-out-placement")  # fmt: skip
    if forced and chosen and set(chosen.get("per_site", {}).values()) != {forced}:
        raise InputError(out / "held_out.json", f"already chose {chosen['per_site']}, not "
                         f"{forced!r}; delete the file to choose again", "per_site")  # fmt: skip
    census_main = Census(cache, fps, main_tasks(d, keys))
    ho = held_out_tasks(d, keys, chosen.get("per_site", {}))
    census_ho = Census(cache, fps, ho) if chosen else None
    n_wp = {n: len(s.waypoints) for n, s in sites.items()}
    todo = [
        t
        for t in census_main.missing + census_main.stale
        if opts.rerun_stale or t in census_main.missing
    ]
    todo_ho = (
        []
        if census_ho is None
        else census_ho.missing + (census_ho.stale if opts.rerun_stale else [])
    )  # noqa: E501
    if census_ho is None:
        todo_ho = ho  # the candidate is chosen after the main runs: all of them are to run
    phases = {"main": todo, "held-out": todo_ho, "all": todo + todo_ho}
    est, per = _estimate(d, census_main, phases[opts.phase], opts.jobs, wp, n_wp)
    unbuilt = [f"{s}/{lab}" for s in d.sites for lab in d.placements if (s, lab) not in placements]
    held_note = ""
    if not chosen:
        per_e = ", ".join(f"{e} {sum(1 for t in ho if t.engine == e)}" for e in d.engines)
        held_note = f"{len(ho)} runs ({per_e}); the candidate is chosen after the main runs"
    plan = _plan_text(d, opts, census_main, census_ho, est, per, unbuilt, held_note)
    say(plan)
    if opts.dry_run:
        return {"plan": plan, "summary_text": plan, "dry_run": True}
    stale = census_main.stale + (census_ho.stale if census_ho else [])
    if stale and not (opts.rerun_stale or opts.report_only):
        c = cache.read(stale[0], fps[(stale[0].engine, stale[0].site, stale[0].filter)])
        raise InputError(
            cache.path(stale[0]),
            f"{len(stale)} cached run(s) were made by other code or settings (this one: commit "
            f"{c.fingerprint['commit']}, code {c.fingerprint['code']}; now {commit()}, "
            f"code {code_hash()}); --rerun-stale makes them again, or use another -o",
            "fingerprint",
        )
    errors: list[str] = []
    ctx = RunContext(
        cache, sites, placements, fps, wp, opts.jobs, opts.nice, out, opts.keep_recordings
    )
    if not opts.report_only:
        score_placements(d, placements, out, code_hash(), say, opts.jobs, wp)
    if not opts.report_only and opts.phase in ("main", "all"):
        errors += run_tasks(ctx, todo, say)
    scores = _scores(d, placements, out, code_hash(), say, opts, wp)
    main_rows = _rows(cache, fps, main_tasks(d, keys))
    primary = "robot-run" if "robot-run" in d.engines else d.engines[0]
    if not opts.report_only and opts.phase in ("held-out", "all"):
        if not chosen:
            from runtime.compare.study_stats import correlation_with_ci

            f0 = d.held_out.filters[0]
            missing = sum(
                1
                for t in main_tasks(d, keys)
                if t.engine == primary and t.filter == f0 and t not in main_rows
            )
            if missing and not opts.held_out_placement:
                say(
                    f"held-out test not started: {missing} main {primary} runs with filter {f0} "
                    "are missing (the candidate is chosen from them; or give "
                    "--held-out-placement)"
                )
            else:
                by_p = _by_placement(main_rows, primary, f0)
                flat_scores = {f"{s}/{lab}": v for (s, lab), v in scores.items()}
                corr = correlation_with_ci(flat_scores, by_p, list(range(d.seeds)), n_boot=200)
                site_scores = {s: {lab: scores[(s, lab)] for lab in d.placements} for s in d.sites}
                chosen = choose_candidate(d, corr, site_scores, opts.held_out_placement)
                if chosen:
                    atomic_write_text(out / "held_out.json", json.dumps(chosen, indent=1) + "\n")
                    say(chosen["note"])
                else:
                    say(
                        "no held-out test: no placement of the design is optimized with a cheap "
                        "scorer whose correlation is known (give --held-out-placement)"
                    )
        if chosen:
            ho = held_out_tasks(d, keys, chosen["per_site"])
            cen = Census(cache, fps, ho)
            errors += run_tasks(ctx, cen.missing + (cen.stale if opts.rerun_stale else []), say)
    ho_rows = (
        _rows(cache, fps, held_out_tasks(d, keys, chosen.get("per_site", {}))) if chosen else {}
    )
    from runtime.compare.study_summary import summarize

    rep = summarize(
        d,
        design_path,
        opts,
        sites,
        placements,
        scores,
        main_rows,
        ho_rows,
        chosen,
        cache,
        fps,
        keys,
        primary,
    )
    from runtime.compare.study_report import write

    rep = write(rep, out)
    rep["errors"] = errors
    rep["summary_text"] = (
        f"wrote {rep['files']['markdown']}: {rep['present']} of {rep['expected']} runs"
        + (f", {rep['missing']} missing" if rep["missing"] else "")
        + (f", {rep['stale']} from other code left out" if rep["stale"] else "")
        + (
            f"; {len(errors)} run(s) failed with a runtime error:\n  " + "\n  ".join(errors)
            if errors
            else ""
        )
        + "\n"
        + "\n".join(f"{g['status']}: {g['goal']}" for g in rep["goals"])
    )
    return rep


def _existing(d: Design, out: Path):
    """The sites and placements a report folder already holds (dry runs, reports)."""
    from placement.placement_file import load_placement

    sites, placements = {}, {}
    for s in d.sites:
        for lab in d.placements:
            p = out / "placements" / s / f"{lab}.yaml"
            if p.is_file():
                pl = load_placement(p)
                placements[(s, lab)] = pl
                sites.setdefault(s, pl.site)
    return sites, placements


def _scores(d, placements, out, code, say, opts, wp) -> dict:
    from runtime.compare.study_placements import _read_scores

    got = {}
    for s in d.sites:
        data = _read_scores(out / "placements" / s / "scores.json")
        for lab in d.placements:
            if (s, lab) in placements and lab in data:
                got[(s, lab)] = dict(data[lab].get("scores", {}))
            else:
                got[(s, lab)] = {}
    return got


def _rows(cache: RunCache, fps: dict, tasks: list[Task]) -> dict:
    """Valid cached rows by task."""
    return Census(cache, fps, tasks).valid


def _by_placement(rows: dict, engine: str, filt: str) -> dict:
    out: dict = {}
    for t, c in rows.items():
        if t.engine == engine and t.filter == filt:
            out.setdefault(f"{t.site}/{t.placement}", []).append(c.row)
    return out


def _read_choice(out: Path) -> dict:
    p = out / "held_out.json"
    if not p.is_file():
        return {}
    from plumbing.yaml_input import read_bounded

    try:
        data = json.loads(read_bounded(p, 1 << 16, "held-out choice").decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as err:
        raise InputError(p, f"corrupt file ({str(err)[:100]}); delete it to choose again") from None
    if not isinstance(data, dict) or not isinstance(data.get("per_site"), dict):
        raise InputError(p, "corrupt file (no per_site mapping); delete it to choose again")
    return data


__all__ = ["choose_candidate", "held_out_tasks", "main_tasks", "run_study"]

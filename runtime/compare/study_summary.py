"""The figures of a declared experiment's report, from the cached runs (whatever part of them
the cache holds): outcomes, correlations, the thesis's question per filter, the held-out test,
the engines' speed and agreement, and the goals as met, missed or pending."""

from __future__ import annotations

import datetime as dt
import math
import shlex
import sys

from runtime.compare.stats import paired_ci, run_mean_error
from runtime.compare.study_placements import route_length
from runtime.compare.study_report import outcome_table
from runtime.compare.study_stats import correlation_with_ci, held_out_test, speeds_by_group

EKF_GOAL = 0.8
SPEED_GOAL = 20.0


def _recipe_text(prov: dict) -> str:
    r = prov.get("recipe", {})
    alg = r.get("algorithm", prov.get("algorithm", "?"))
    if alg == "none":
        return "no markers"
    if alg == "hc-sim":
        return (
            f"HC on sim ({r.get('filter')}), {r.get('evaluations')} evaluations x "
            f"M={r.get('runs')} from {r.get('start')}"
        )
    runs = f", best of {r['runs']}" if r.get("runs", 1) > 1 else ""
    return f"{alg} --scorer {r.get('scorer')}{runs}"


def summarize(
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
) -> dict:
    from runtime.compare.fingerprint import code_hash, commit
    from runtime.compare.study_tasks import Census, held_out_tasks, main_tasks

    f0 = d.held_out.filters[0]
    mt = main_tasks(d, keys)
    ht = held_out_tasks(d, keys, chosen.get("per_site", {}))
    cm, ch = Census(cache, fps, mt), Census(cache, fps, ht)
    rows_all = {**main_rows, **ho_rows}
    run_commits = sorted({c.fingerprint.get("commit", "?") for c in rows_all.values()})
    # outcomes per engine, filter, site, placement
    grouped: dict = {}
    for t, c in main_rows.items():
        grouped.setdefault(t.engine, {}).setdefault(t.filter, {}).setdefault(t.site, {}).setdefault(
            t.placement, []
        ).append(c.row)
    outcomes = {
        e: {
            f: {
                s: {
                    lab: outcome_table(sorted(rows, key=lambda r: r["seed"]))
                    for lab, rows in _ordered(by_p, d.placements)
                }
                for s, by_p in by_s.items()
            }
            for f, by_s in by_f.items()
        }
        for e, by_f in grouped.items()
    }
    site_scores = {s: {lab: scores.get((s, lab), {}) for lab in d.placements} for s in d.sites}
    flat_scores = {f"{s}/{lab}": v for (s, lab), v in scores.items()}
    correlations: dict = {}
    for e, by_f in grouped.items():
        for f, by_s in by_f.items():
            by_p = {f"{s}/{lab}": rows for s, bp in by_s.items() for lab, rows in bp.items()}
            correlations.setdefault(e, {})[f] = correlation_with_ci(
                flat_scores, by_p, list(range(d.seeds))
            )
    # the same within each site (its own scale of dm²), Spearman only
    per_site_corr: dict = {}
    if len(d.sites) > 1:
        for e, by_f in grouped.items():
            for f, by_s in by_f.items():
                for s, bp in by_s.items():
                    c = correlation_with_ci(site_scores[s], bp, list(range(d.seeds)), n_boot=500)
                    per_site_corr.setdefault(e, {}).setdefault(f, {})[s] = {
                        sc: {k: {"spearman": v[k]["spearman"], "spearman_ci": v[k]["spearman_ci"],
                                 "n": v[k]["n"]} for k in v}
                        for sc, v in c.items()
                    }  # fmt: skip
    # the thesis's question: uniform vs cd-set, cd-set vs none, per engine, filter, site
    thesis = {}
    for e, by_f in grouped.items():
        for f, by_s in by_f.items():
            for s, bp in by_s.items():
                if not all(lab in bp for lab in ("uniform", "cd-set", "none")):
                    continue
                thesis[f"{e}, {f}, {s}"] = {
                    "uniform_minus_cd": _pair(bp["uniform"], bp["cd-set"]),
                    "cd_minus_none": _pair(bp["cd-set"], bp["none"]),
                }
    # held-out
    tests = {}
    ho_grouped: dict = {}
    for t, c in ho_rows.items():
        ho_grouped.setdefault((t.engine, t.filter, t.site), {}).setdefault(t.placement, []).append(
            c.row
        )
    for (e, f, s), bp in sorted(ho_grouped.items()):
        cand = chosen["per_site"].get(s)
        if cand in bp and "uniform" in bp:
            tests[f"{e}, {f}, {s}: {cand} − uniform"] = dict(
                held_out_test(bp[cand], bp["uniform"]), engine=e, filter=f, site=s, candidate=cand
            )
    held = {
        "choice_note": chosen.get("note", "The candidate is chosen once the main runs are in."),
        "candidate": chosen,
        "seeds": [d.held_out.seed0, d.held_out.seed0 + d.held_out.seeds - 1],
        "tests": tests,
    }
    # engines: speed over the cells both made, and agreement
    speeds = speeds_by_group([(t, c.cost) for t, c in rows_all.items()])
    agreement = {}
    for f in d.filters:
        for s in d.sites:
            rr = [
                _cell_row(t, c)
                for t, c in main_rows.items()
                if t.engine == "robot-run" and t.filter == f and t.site == s
            ]
            fa = [
                _cell_row(t, c)
                for t, c in main_rows.items()
                if t.engine == "fast" and t.filter == f and t.site == s
            ]
            if rr and fa:
                agreement[f"{f}, {s}"] = _pair(rr, fa)
    goals = _goals(d, correlations, tests, speeds, cm, primary, f0)
    title = "Placement experiment on " + " and ".join(d.sites) + " (" + ", ".join(d.engines) + ")"
    return {
        "title": title,
        "date": dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "command": opts.command or shlex.join(["robot-place", *sys.argv[1:]]),
        "commit": commit(),
        "code": code_hash(),
        "run_commits": run_commits,
        "design_file": _display(design_path),
        "design": dict(d.model_dump(), k_note=_k_note(d, sites)),
        "primary": {"engine": primary, "filter": f0},
        "expected": len(mt) + len(ht),
        "present": len(cm.valid) + len(ch.valid),
        "missing": len(cm.missing) + len(ch.missing),
        "stale": len(cm.stale) + len(ch.stale),
        "sites": {
            n: {
                "source": _site_source(d.sites[n]),
                "waypoints": len(s.waypoints),
                "route_m": route_length(s),
                "k": d.sites[n].k,
            }
            for n, s in sites.items()
        },
        "placements": {
            s: {
                lab: {
                    "markers": len(placements[(s, lab)].markers),
                    "recipe": _recipe_text(placements[(s, lab)].provenance or {}),
                    "file": f"placements/{s}/{lab}.yaml",
                }
                for lab in d.placements
                if (s, lab) in placements
            }
            for s in d.sites
        },
        "scores": site_scores,
        "outcomes": outcomes,
        "correlations": correlations,
        "correlations_per_site": per_site_corr,
        "thesis": thesis,
        "held_out": held,
        "speed": speeds,
        "agreement": agreement,
        "goals": goals,
        "runs": {
            str(t.relpath()): dict(c.row, cost=c.cost, commit=c.fingerprint.get("commit"))
            for t, c in rows_all.items()
        },
    }


def _ordered(by_p: dict, order: list[str]):
    return [(lab, by_p[lab]) for lab in order if lab in by_p]


def _cell_row(t, c) -> dict:
    return dict(c.row, seed=f"{t.placement}:{t.seed}")


def _pair(a: list[dict], b: list[dict]) -> dict:
    return {
        "error": paired_ci(a, b, run_mean_error),
        "reached": paired_ci(a, b, lambda r: float(r["reached"])),
    }


def _k_note(d, sites) -> str:
    parts = []
    for n, s in sites.items():
        parts.append(
            f"{n}: k = {d.sites[n].k} on {route_length(s):.1f} m "
            f"({d.sites[n].k / route_length(s):.3f} per m)"
        )
    return "; ".join(parts) + (
        ".  The design file states why (same markers per metre of route as ECS's 20 on its 45.0 m)."
    )


def _site_source(decl) -> str:
    if decl.site is not None:
        return "bundled ECS site" if decl.site == "ecs" else decl.site
    return f"`robot-place site` on map {decl.map}, route {decl.route}"


def _display(path) -> str:
    from pathlib import Path

    from runtime.compare.study_design import DEFAULT_DESIGN

    p = Path(path)
    if p.resolve() == DEFAULT_DESIGN.resolve():
        return "two-sites (bundled: runtime/compare/two_sites.yaml)"
    return str(path)


def _goals(d, corr, tests, speeds, cm, primary, f0) -> list[dict]:
    missing = sum(1 for t in cm.missing + cm.stale if t.engine == primary and t.filter == f0)
    pend = f" (pending: {missing} main runs missing)" if missing else ""
    out = []
    gs = d.goal_scorer or "ekf"
    c = corr.get(primary, {}).get(f0, {}).get(gs, {}).get("mean_waypoint_error_m")
    if c is None or c.get("spearman") is None:
        out.append(
            {
                "goal": f"{gs} |ρ| with the mean waypoint error ≥ {EKF_GOAL}",
                "status": "not measured",
                "detail": f"no correlation yet{pend}",
            }
        )
    else:
        rho = c["spearman"]
        ok = abs(rho) >= EKF_GOAL and rho > 0
        out.append(
            {
                "goal": f"{gs} |ρ| with the mean waypoint error ≥ {EKF_GOAL} ({primary}, {f0})",
                "status": ("met" if ok else "missed") + (" so far" if missing else ""),
                "detail": f"ρ = {rho:+.2f}, 95 % CI {_ci(c['spearman_ci'])}, "
                f"over {c['n']} placements"
                + (
                    f" (a negative ρ means lower {gs} scores went with larger errors)"
                    if rho < 0
                    else ""
                )
                + pend,
            }
        )
    per_site = {}
    for t in tests.values():
        if t["engine"] == primary and t["filter"] == f0:
            ci = t["mean_waypoint_error_m"]
            per_site[t["site"]] = (
                ci.get("diff") is not None and ci["excludes_zero"] and ci["diff"] < 0,
                ci,
                t["candidate"],
            )
    goal = (
        "a cheap-scorer placement beats uniform on mean waypoint error, CI excluding a tie, "
        "on every site (held-out seeds)"
    )
    if len(per_site) < len(d.sites):
        out.append(
            {
                "goal": goal,
                "status": "not measured",
                "detail": "held-out runs missing for "
                + ", ".join(s for s in d.sites if s not in per_site),
            }
        )
    else:
        ok = all(v[0] for v in per_site.values())
        out.append(
            {
                "goal": goal,
                "status": "met" if ok else "missed",
                "detail": "; ".join(
                    f"{s}: {v[2]} − uniform {v[1]['diff']:+.3f} m "
                    f"[{v[1]['low']:+.3f}, {v[1]['high']:+.3f}]"
                    if v[1].get("diff") is not None
                    else f"{s}: too few runs"
                    for s, v in per_site.items()
                ),
            }
        )
    sp = speeds.get("all sites", {})
    r = sp.get("ratio_median_cpu")
    if r is None:
        out.append(
            {
                "goal": f"fast engine ≥ {SPEED_GOAL:g}x faster than robot-run per run",
                "status": "not measured",
                "detail": "no run made by both engines",
            }
        )
    else:
        out.append(
            {
                "goal": f"fast engine ≥ {SPEED_GOAL:g}x faster than robot-run per run",
                "status": "met" if r >= SPEED_GOAL else "missed",
                "detail": f"median CPU per run {sp['robot-run']['median_cpu_s']:.1f} s vs "
                f"{sp['fast']['median_cpu_s']:.1f} s: {r:.1f}x (wall "
                f"{_num(sp['ratio_median_wall'])}x), over {sp['cells']} runs made by both; "
                f"the median of each run's own ratio {_num(sp.get('ratio_paired_median_cpu'))}x, "
                f"of the total CPU {_num(sp.get('ratio_total_cpu'))}x"
                + "".join(
                    f"; {g.removeprefix('all sites, ')} {_num(v.get('ratio_median_cpu'))}x"
                    for g, v in speeds.items()
                    if g.startswith("all sites, ") and v.get("ratio_median_cpu") is not None
                ),
            }
        )
    return out


def _ci(c) -> str:
    return "–" if not c else f"[{c[0]:+.2f}, {c[1]:+.2f}]"


def _num(v) -> str:
    return "?" if v is None or not math.isfinite(v) else f"{v:.1f}"


__all__ = ["summarize"]

"""The comparison report: groups of runs per placement → Markdown + PNGs + JSON.

``build_report(groups, placements, ...)`` computes every scorer's value for each placement
(:mod:`.scores`), the outcome aggregates (:mod:`.stats`), the correlations between them, and
writes ``report.md``, ``report.json``, ``reached.png`` (fig. 5.6) and ``errors.png`` (fig. 5.5)
into the report directory, each through a temporary file.

The ``sim`` score of a placement is computed on seeds ``sim_seed ..`` (default 1000 on), never
the seeds of the runs being compared, so the correlation of ``sim`` with the outcome is not the
outcome correlated with itself.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from plumbing.atomic import atomic_write_text
from plumbing.json_default import json_default
from runtime.compare import plots
from runtime.compare.scores import CHEAP_SCORERS, patch_scores, sim_score
from runtime.compare.stats import aggregate, correlations


def _write_text(path: Path, text: str) -> str:
    return str(atomic_write_text(path, text))


def _f(v, fmt="{:.3f}") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return fmt.format(v)


def compute(
    groups: dict[str, list[dict]],
    placements: dict[str, object],
    sim_runs: int = 10,
    sim_seed: int = 1000,
    workers: int | None = None,
    progress=None,
    route_limit: int | None = None,
) -> dict:
    scores: dict[str, dict[str, float]] = {}
    sim_info: dict[str, dict] = {}
    scorer = None
    if sim_runs > 0:
        from runtime.simscore import SimScorer

        scorer = SimScorer(runs=sim_runs, seed=sim_seed, workers=workers, route_limit=route_limit)
    try:
        for lab, pl in placements.items():
            if progress:
                progress(f"scoring {lab} ...")
            scores[lab] = patch_scores(pl)
            if scorer is not None:
                v, summ = sim_score(pl, sim_runs, sim_seed, scorer=scorer)
                scores[lab]["sim"] = v
                sim_info[lab] = {k: summ[k] for k in ("score", "stderr", "runs", "completed")}
    finally:
        if scorer is not None:
            scorer.close()
    outcomes = {lab: aggregate(rows) for lab, rows in groups.items()}
    return {
        "placements": {
            lab: {
                "markers": len(placements[lab].markers),
                "site": str(getattr(placements[lab].site, "name", "") or ""),
                "source": _display_path(getattr(placements[lab], "path", None)),
                "provenance": dict(getattr(placements[lab], "provenance", {}) or {}),
            }
            for lab in placements
        },
        "scores": scores,
        "sim_scorer": {"runs": sim_runs, "seed0": sim_seed, "per_placement": sim_info},
        "outcomes": outcomes,
        "correlations": correlations(scores, outcomes),
        "runs": groups,
    }


def markdown(rep: dict, title: str = "Placement comparison") -> str:
    sc, out = rep["scores"], rep["outcomes"]
    labels = list(out)
    scorer_names = [s for s in (*CHEAP_SCORERS, "sim") if any(s in sc.get(p, {}) for p in labels)]
    L = [f"# {title}", ""]
    if rep.get("intro"):
        L += [rep["intro"], ""]
    L += ["## Scores (lower is better)", ""]
    L.append("| placement | site | markers | " + " | ".join(scorer_names) + " |")
    L.append("|---|---|---:|" + "---:|" * len(scorer_names))
    for p in labels:
        cells = [_f(sc.get(p, {}).get(s), "{:.4g}") for s in scorer_names]
        info = rep["placements"][p]
        row = f"| {p} | {info.get('site', '')} | {info['markers']} | "
        L.append(row + " | ".join(cells) + " |")
    L += [
        "",
        "g' (`set`), `thesis-count`, `adjacent`, `max-patch` in dm²; `sim` in metres: the mean "
        f"waypoint error over {rep['sim_scorer']['runs']} fast closed-loop runs (seeds from "
        f"{rep['sim_scorer']['seed0']}), unreached waypoints counted as 4 m.",
        "",
        "## Outcomes",
        "",
        "| placement | runs | completed | waypoints reached: mean / median [Q1, Q3] (whiskers) "
        "| mean waypoint error (m) | penalized score (m) | bumps per leg | failures |",
        "|---|---:|---:|---|---:|---:|---:|---|",
    ]
    for p in labels:
        o = out[p]
        w = o["reached_whiskers"] or {}
        reasons = "; ".join(f"{k}: {v}" for k, v in o["failure_reasons"].items()) or "–"
        L.append(
            f"| {p} | {o['runs']} | {o['completed']} | {_f(o['reached_mean'], '{:.2f}')} / "
            f"{_f(w.get('median'), '{:g}')} [{_f(w.get('q1'), '{:g}')}, {_f(w.get('q3'), '{:g}')}]"
            f" ({_f(w.get('low_whisker'), '{:g}')}–{_f(w.get('high_whisker'), '{:g}')}) | "
            f"{_f(o['mean_waypoint_error_m'])} | {_f(o['penalized_score_m'])} | "
            f"{_f(o['bumps_per_leg'])} | {reasons} |"
        )
    L += [
        "",
        "Waypoints reached count the start (first row of Tables E.1–E.6).  Mean waypoint error: "
        "over the waypoints each run reached, then over runs.",
        "",
        "![waypoints reached](reached.png)",
        "",
        "![error by waypoint](errors.png)",
        "",
        "## Correlation of each scorer with the outcome (across placements)",
        "",
        "Spearman ρ / Pearson r.  A good scorer (lower = better) correlates *negatively* with "
        "waypoints reached and *positively* with the errors.",
        "",
        "| scorer | vs reached | vs mean error | vs penalized score | n |",
        "|---|---|---|---|---:|",
    ]
    for s, d in rep["correlations"].items():

        def c(k, d=d):
            x = d.get(k, {})
            if x.get("spearman") is None:
                return "–"
            return f"{x['spearman']:+.2f} / {x['pearson']:+.2f}"

        n = d.get("reached_mean", {}).get("n", 0)
        L.append(
            f"| {s} | {c('reached_mean')} | {c('mean_waypoint_error_m')} | "
            f"{c('penalized_score_m')} | {n} |"
        )
    L += [
        "",
        "## Runs (Tables E.1–E.6: the robot's true distance to each waypoint in m, bumps in "
        "brackets; waypoint 0 is the start)",
        "",
    ]
    for p in labels:
        rows = rep["runs"][p]
        n_wp = out[p]["n_waypoints"]
        L.append(f"### {p}")
        L.append("")
        L.append("| waypoint | " + " | ".join(f"run {r['seed']}" for r in rows) + " |")
        L.append("|---:|" + "---|" * len(rows))
        for i in range(n_wp):
            cells = []
            for r in rows:
                w = next((w for w in r["waypoints"] if w["waypoint"] == i), None)
                if w is None:
                    cells.append("")
                elif w["error_m"] is None:
                    cells.append(
                        f"Err ({w['bumps']})" if "distance" in r["reason"] else f"– ({w['bumps']})"
                    )
                else:
                    cells.append(f"{w['error_m']:.2f} ({w['bumps']})")
            L.append(f"| {'start' if i == 0 else i} | " + " | ".join(cells) + " |")
        L.append("")
    if rep.get("extra_md"):
        L += [rep["extra_md"], ""]
    return "\n".join(L) + "\n"


def write_report(rep: dict, out_dir: Path, title: str = "Placement comparison") -> dict:
    out_dir.mkdir(parents=True, exist_ok=True)
    groups = rep["runs"]
    n_wp = max((o["n_waypoints"] for o in rep["outcomes"].values()), default=1)
    files = {
        "reached_png": plots.reached_boxplot(groups, out_dir / "reached.png", n_wp),
        "errors_png": plots.error_lines(groups, out_dir / "errors.png", n_wp),
    }
    files["markdown"] = _write_text(out_dir / "report.md", markdown(rep, title))
    rep = dict(rep, files=files)
    files["json"] = _write_text(
        out_dir / "report.json", json.dumps(rep, indent=1, default=json_default) + "\n"
    )
    return rep


def _display_path(path) -> str:
    """A placement's file as a report shows it: a bundled one by its name, another relative to
    the working folder where it lies below it, so a committed report names no machine's paths."""
    if not path:
        return ""
    from pathlib import Path

    from placement.placement_file import BUNDLED_DIR

    p = Path(path).resolve()
    if p.parent == BUNDLED_DIR.resolve():
        return f"{p.name} (bundled)"
    try:
        return str(p.relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)

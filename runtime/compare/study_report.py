"""The report of a declared experiment: ``report.md``, ``report.json`` and ``scorers.png``
(every scorer against the mean waypoint error, one point per placement and site), each
written atomically.  It can be made from a partial cache: every table says how many runs it
holds, and the head of the report how many are missing."""

from __future__ import annotations

import json
import math
from pathlib import Path

from plumbing.atomic import atomic_write_text
from plumbing.json_default import json_default
from runtime.compare.stats import aggregate


def _f(v, fmt="{:.3f}") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return fmt.format(v)


def _ci(c: list | None, fmt="{:+.2f}") -> str:
    return "–" if not c else f"[{fmt.format(c[0])}, {fmt.format(c[1])}]"


def _diff(ci: dict, fmt="{:+.3f}") -> str:
    if not ci or ci.get("diff") is None:
        return "– (too few paired runs)"
    tie = "excludes a tie" if ci["excludes_zero"] else "includes a tie"
    return (
        f"{fmt.format(ci['diff'])} [{fmt.format(ci['low'])}, {fmt.format(ci['high'])}], "
        f"n = {ci['n']}, {tie}"
    )


def _in_order(names, order: list[str]) -> list[str]:
    """``names`` in the design's order of scorers, any others after them."""
    return [s for s in order if s in names] + sorted(s for s in names if s not in order)


def _gaps(rep: dict) -> str:
    parts = [f"{rep['missing']} missing"] if rep["missing"] else []
    if rep["stale"]:
        parts.append(f"{rep['stale']} from other code or settings left out")
    return f" ({', '.join(parts)})" if parts else ""


def scatter_png(rep: dict, path: Path) -> str | None:
    """Each scorer's value against the mean waypoint error (primary engine, first filter)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from runtime.compare.plots import _save

    eng, filt = rep["primary"]["engine"], rep["primary"]["filter"]
    outs = rep["outcomes"].get(eng, {}).get(filt, {})
    scorers = rep["design"]["scorers"]
    if not outs or not scorers:
        return None
    cols = min(3, len(scorers))
    rows = math.ceil(len(scorers) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), squeeze=False)
    markers = "os^vD*"
    for ax, s in zip(axes.flat, scorers):
        all_x = []
        for k, site in enumerate(rep["sites"]):
            xs, ys, labs = [], [], []
            for lab, o in outs.get(site, {}).items():
                x = rep["scores"][site][lab].get(s)
                y = o["mean_waypoint_error_m"]
                if x is not None and y is not None:
                    xs.append(x)
                    ys.append(y)
                    labs.append(lab)
            all_x += xs
            ax.scatter(xs, ys, marker=markers[k % len(markers)], label=site)
            for x, y, lab in zip(xs, ys, labs):
                ax.annotate(lab, (x, y), fontsize=6, alpha=0.7)
        c = rep["correlations"].get(eng, {}).get(filt, {}).get(s, {}).get("mean_waypoint_error_m")
        rho = _f(c.get("spearman") if c else None, "{:+.2f}")
        ax.set_title(f"{s}: ρ = {rho}", fontsize=9)
        if all_x and min(all_x) > 0 and max(all_x) / min(all_x) > 50:
            ax.set_xscale("log")  # the dm² scores of a big real map span decades
        ax.set_xlabel(s + (" (log)" if ax.get_xscale() == "log" else ""), fontsize=8)
        ax.set_ylabel("mean waypoint error (m)", fontsize=8)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(scorers) :]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7)
    fig.suptitle(f"scorers vs outcome ({eng}, filter {filt})", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def build(rep: dict) -> str:
    d = rep["design"]
    L = [f"# {rep['title']}", ""]
    L += [
        f"Command: `{rep['command']}`.  Code: commit {rep['commit']} (code fingerprint "
        f"{rep['code']}; runs from commits {', '.join(rep['run_commits']) or '–'}).  Engines: "
        + ", ".join(f"`{e}`" for e in d["engines"])
        + f".  Design: `{rep['design_file']}`.",
        "",
        f"**Runs in the cache: {rep['present']} of {rep['expected']}"
        + _gaps(rep)
        + ".**"
        + (
            "  This report is partial: its figures will change as the runs come in."
            if rep["missing"] or rep["stale"]
            else ""
        ),
        "",
        "## Sites",
        "",
        "| site | source | route points | route (m) | k | markers per m |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for name, s in rep["sites"].items():
        L.append(
            f"| {name} | {s['source']} | {s['waypoints']} | {s['route_m']:.1f} | {s['k']} | "
            f"{s['k'] / s['route_m']:.3f} |"
        )
    L += [
        "",
        f"k per site: {d['k_note']}",
        "",
        "## Placements and their scores (lower is better)",
        "",
    ]
    sc_names = d["scorers"]
    L.append("| site | placement | markers | recipe | " + " | ".join(sc_names) + " |")
    L.append("|---|---|---:|---|" + "---:|" * len(sc_names))
    for site, pls in rep["placements"].items():
        for lab, p in pls.items():
            cells = [_f(rep["scores"][site][lab].get(s), "{:.4g}") for s in sc_names]
            L.append(
                f"| {site} | {lab} | {p['markers']} | {p['recipe']} | " + " | ".join(cells) + " |"
            )
    L += [
        "",
        "`set`, `thesis-count`, `adjacent`, `max-patch` in dm²; `ekf` and its variants the "
        "expected position σ "
        f"(m); `sim` the mean waypoint error of {d['sim']['runs']} fast runs with the "
        f"`{d['sim']['filter']}` filter on seeds {d['sim']['seed0']}.. (not the runs' seeds), "
        "unreached waypoints at 4 m.",
        "",
        "## Outcomes",
        "",
    ]
    for eng, by_f in rep["outcomes"].items():
        for filt, by_site in by_f.items():
            L += [
                f"### {eng}, filter `{filt}`",
                "",
                "| site | placement | runs | completed | waypoints reached | mean waypoint error "
                "(m) | penalized (m) | failures |",
                "|---|---|---:|---:|---:|---:|---:|---|",
            ]
            for site, by_p in by_site.items():
                for lab, o in by_p.items():
                    L.append(
                        f"| {site} | {lab} | {o['runs']} | {o['completed']} | "
                        f"{_f(o['reached_mean'], '{:.2f}')} | "
                        f"{_f(o['mean_waypoint_error_m'])} | {_f(o['penalized_score_m'])} | "
                        + ("; ".join(f"{k}: {v}" for k, v in o["failure_reasons"].items()) or "–")
                        + " |"
                    )
            L.append("")
    L += [
        "## Scorers against the outcome, across all placements of all sites",
        "",
        "Spearman ρ and Pearson r with 95 % bootstrap CIs (placements and paired seeds "
        "resampled).  A scorer that predicts (lower = better) correlates positively with the "
        "mean waypoint error and negatively with the waypoints reached.  Scores of different "
        "sites share one axis as the optimizer sees them.",
        "",
    ]
    for eng, by_f in rep["correlations"].items():
        for filt, by_s in by_f.items():
            L += [
                f"### {eng}, filter `{filt}`",
                "",
                "| scorer | ρ vs mean error | r vs mean error | ρ vs reached | r vs reached | n |",
                "|---|---|---|---|---|---:|",
            ]
            for s in _in_order(by_s, rep["design"]["scorers"]):
                c = by_s[s]
                e, r = c["mean_waypoint_error_m"], c["reached"]
                L.append(
                    f"| {s} | {_f(e['spearman'], '{:+.2f}')} {_ci(e['spearman_ci'])} | "
                    f"{_f(e['pearson'], '{:+.2f}')} {_ci(e['pearson_ci'])} | "
                    f"{_f(r['spearman'], '{:+.2f}')} {_ci(r['spearman_ci'])} | "
                    f"{_f(r['pearson'], '{:+.2f}')} {_ci(r['pearson_ci'])} | {e['n']} |"
                )
            L.append("")
    L += ["![scorers against the mean waypoint error](scorers.png)", ""]
    if rep.get("correlations_per_site"):
        L += ["Within each site (Spearman ρ with the mean waypoint error, 95 % CI):", ""]
        for eng, by_f in rep["correlations_per_site"].items():
            for filt, by_site in by_f.items():
                sites = list(by_site)
                L += [f"| {eng}, `{filt}`: scorer | " + " | ".join(sites) + " |",
                      "|---|" + "---|" * len(sites)]  # fmt: skip
                names = {s: 1 for v in by_site.values() for s in v}
                for sc in _in_order(names, rep["design"]["scorers"]):
                    cells = []
                    for site in sites:
                        e = by_site[site].get(sc, {}).get("mean_waypoint_error_m", {})
                        rho = _f(e.get("spearman"), "{:+.2f}")
                        cells.append(f"{rho} {_ci(e.get('spearman_ci'))} (n = {e.get('n', 0)})")
                    L.append(f"| {sc} | " + " | ".join(cells) + " |")
                L.append("")
    L += [
        "## The thesis's question in both worlds",
        "",
        "The thesis (§5.4) found uniform better than cd (on g') and cd no better than none.  "
        "Paired differences (mean waypoint error over the reached waypoints, m; waypoints "
        "reached), per filter and site:",
        "",
    ]
    if not rep["thesis"]:
        L.append("- not measured: needs runs of `none`, `uniform` and `cd-set` on a site.")
    for key, t in rep["thesis"].items():
        L.append(
            f"- {key}: uniform − cd-set error {_diff(t['uniform_minus_cd']['error'])}; "
            f"reached {_diff(t['uniform_minus_cd']['reached'], '{:+.2f}')}.  cd-set − none "
            f"error {_diff(t['cd_minus_none']['error'])}; reached "
            f"{_diff(t['cd_minus_none']['reached'], '{:+.2f}')}"
        )
    L += ["", "## Held-out test: the best cheap scorer's placement against uniform", ""]
    h = rep["held_out"]
    L.append(h.get("choice_note", "–"))
    L.append("")
    for key, t in h.get("tests", {}).items():
        L += [
            f"- {key} ({t['runs'][0]} / {t['runs'][1]} runs):",
            f"  - mean waypoint error: {_diff(t['mean_waypoint_error_m'])}",
            f"  - penalized error: {_diff(t['penalized_error_m'])}",
            f"  - waypoints reached: {_diff(t['reached'], '{:+.2f}')}",
            f"  - runs completed (rate): {_diff(t['completed'], '{:+.2f}')}",
        ]
    L += ["", "## Engines: speed and agreement", ""]
    for site, sp in rep["speed"].items():
        if not sp.get("cells"):
            L.append(f"- {site}: no cell run by both engines yet")
            continue
        r, f = sp["robot-run"], sp["fast"]
        L.append(
            f"- {site} ({sp['cells']} runs made by both engines): robot-run median "
            f"{r['median_wall_s']:.1f} s wall, {r['median_cpu_s']:.1f} s CPU per run; fast "
            f"{f['median_wall_s']:.1f} s wall, {f['median_cpu_s']:.1f} s CPU; ratio "
            f"{_f(sp['ratio_median_cpu'], '{:.1f}')}x CPU, "
            f"{_f(sp['ratio_median_wall'], '{:.1f}')}x wall; the median of each run's own "
            f"ratio {_f(sp.get('ratio_paired_median_cpu'), '{:.1f}')}x, of the total CPU "
            f"{_f(sp.get('ratio_total_cpu'), '{:.1f}')}x"
            + (
                f"; the filter {f['median_filter_s']:.2f} s of a fast run, so no fast engine "
                f"running it passes {_f(sp['ratio_cpu_ceiling'], '{:.1f}')}x"
                if "median_filter_s" in f
                else ""
            )
        )
    for key, a in rep["agreement"].items():
        L.append(
            f"- agreement {key}: robot-run − fast, error {_diff(a['error'])}; reached "
            f"{_diff(a['reached'], '{:+.2f}')}"
        )
    L += ["", "## Goals", ""]
    for g in rep["goals"]:
        L.append(f"- **{g['status']}**: {g['goal']} — {g['detail']}")
    L.append("")
    return "\n".join(L) + "\n"


def write(rep: dict, out_dir: Path) -> dict:
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {"png": scatter_png(rep, out_dir / "scorers.png")}
    files["markdown"] = str(atomic_write_text(out_dir / "report.md", build(rep)))
    rep = dict(rep, files=files)
    files["json"] = str(
        atomic_write_text(
            out_dir / "report.json", json.dumps(rep, indent=1, default=json_default) + "\n"
        )
    )
    return rep


def outcome_table(rows: list[dict]) -> dict:
    a = aggregate(rows)
    return {
        k: a[k]
        for k in (
            "runs",
            "completed",
            "reached_mean",
            "mean_waypoint_error_m",
            "penalized_score_m",
            "failure_reasons",
        )
    }


__all__ = ["build", "outcome_table", "write"]

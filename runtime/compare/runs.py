"""The run rows of a comparison, grouped by placement label: read from recordings, or made by
simulated runs (:mod:`runtime.compare.outcomes` holds the row of one run)."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

from runtime.compare.options import Simulation

Progress = Callable[[str], None]


def load_placements(paths: list[str]) -> dict[str, object]:
    """Placements by label (the file's stem; ``-2``, ``-3`` .. for repeated stems)."""
    from placement.placement_file import load_placement

    out = {}
    for p in paths:
        pl = load_placement(p)
        lab = Path(p).stem
        k, base = 2, lab
        while lab in out:
            lab, k = f"{base}-{k}", k + 1
        out[lab] = pl
    return out


def label_for(pl, known: dict[str, object]) -> str:
    """The label of a known placement with the same markers, else one from its provenance."""
    from runtime.compare.outcomes import marker_key

    key = marker_key(pl.markers)
    for lab, other in known.items():
        if marker_key(other.markers) == key:
            return lab
    prov = getattr(pl, "provenance", {}) or {}
    return f"{prov.get('algorithm', 'placement')}-{key[:6]}"


def _read_run(path, force: bool):
    """One recording's run row; what its file lost to damage is said on stderr, always."""
    from runtime.compare import outcomes

    row, pl = outcomes.from_recording(path, force=force)
    if row.get("integrity"):
        print(row["integrity"], file=sys.stderr, flush=True)
    return row, pl


def recorded_runs(
    recordings: list[Path], placements: dict, force: bool = False
) -> dict[str, list[dict]]:
    """Run rows of ``recordings`` by placement label; a recording's placement that is not in
    ``placements`` is added to it under a label of its own."""
    groups: dict[str, list[dict]] = {}
    for path in recordings:
        row, pl = _read_run(path, force)
        lab = label_for(pl, placements)
        if lab not in placements:
            placements[lab] = pl
        row["placement"] = lab
        groups.setdefault(lab, []).append(row)
    return _by_seed(groups)


def simulated_runs(
    sim: Simulation, placements: dict, out_dir: Path, progress: Progress
) -> dict[str, list[dict]]:
    """Run rows of ``sim.runs`` simulated runs of each placement; the ``robot-run`` engine
    keeps its recordings in ``out_dir/recordings`` (a rerun skips finished ones)."""
    from runtime.compare import outcomes

    groups: dict[str, list[dict]] = {}
    if sim.engine == "fast":
        for lab, pl in placements.items():
            progress(f"simulating {sim.runs} fast runs of {lab} ...")
            rows, _ = outcomes.fast_runs(
                pl.site, pl.markers, sim.runs, sim.seed, sim.workers, route_limit=sim.waypoints
            )
            groups[lab] = rows
        return groups
    rec_dir = Path(out_dir) / "recordings"
    extra = ["--waypoints", str(sim.waypoints)] if sim.waypoints else []
    paths = [(lab, str(pl.path)) for lab, pl in placements.items()]

    def tick(done, total):
        progress(f"robot-run {done}/{total}")

    recs = outcomes.simulate_robot_runs(paths, sim.runs, rec_dir, sim.jobs, sim.seed, extra, tick)
    for lab, path in sorted(recs):
        row, _ = _read_run(path, False)
        row["placement"] = lab
        groups.setdefault(lab, []).append(row)
    return _by_seed(groups)


def _by_seed(groups: dict[str, list[dict]]) -> dict[str, list[dict]]:
    for rows in groups.values():
        rows.sort(key=lambda r: r["seed"])
    return groups


__all__ = ["label_for", "load_placements", "recorded_runs", "simulated_runs"]

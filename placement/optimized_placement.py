"""From an optimizer's selection to a :class:`~placement.placement_file.Placement`: the best of
``runs`` seeded runs, issuable tag IDs and the provenance a placement file records (what
``robot-place optimize`` writes, and what the experiment's own placements are made of)."""

from __future__ import annotations

from plumbing.errors import InputError


def assign_tag_ids(k: int) -> list[int]:
    """The first ``k`` issuable RCTag IDs (``codec.valid_ids()``, ascending).

    Every issuable code has the same minimum Hamming distance (6) to all other codes and
    rotations, so no choice among them is more robust; ascending IDs are the simplest.
    """
    import codec

    ids = codec.valid_ids()
    if k > len(ids):
        raise InputError("<arg>", f"only {len(ids)} valid RCTag IDs exist, asked for {k}", "-k")
    return [int(i) for i in ids[:k]]


def optimize_to_placement(
    problem, site, poses, alg, k, seed, runs, scorer, params, frac, sample_seed, progress=True
):
    """Run ``runs`` seeded optimizations, keep the best, and build the :class:`Placement`;
    returns ``(placement, summary)``.  ``progress`` shows each run's progress on stderr."""
    from placement.optimizers import optimize
    from placement.placement_file import Marker, Placement, check_markers
    from plumbing.progress import ProgressLine

    best = None
    run_scores = []
    total_s = 0.0
    for r in range(runs):
        label = f"{alg} k={k}" + (f" run {r + 1}/{runs}" if runs > 1 else "")
        bar = ProgressLine(label, enabled=progress)
        try:
            res = optimize(problem, alg, k, seed=seed + r, scorer=scorer, progress=bar, **params)
        except TypeError as err:  # an unknown --param
            raise InputError("<arg>", f"{alg}: {err}", "--param") from None
        finally:
            bar.close()
        run_scores.append(float(res.score))
        total_s += float(res.seconds)
        if best is None or res.score < best.score:
            best = res
    idx = sorted(int(i) for i in best.indices)
    ids = assign_tag_ids(len(idx))
    markers = [
        Marker(tag, float(poses[i, 0]), float(poses[i, 1]), float(poses[i, 2]))
        for tag, i in zip(ids, idx)
    ]
    # Never write a file that the loader would refuse.
    check_markers(site, markers, "<optimizer output>")
    prov = {
        "algorithm": alg,
        "params": dict(best.params or {}),
        "seed": int(best.seed),
        "sample_fraction": frac,
        "sample_seed": sample_seed,
        "score": float(best.score),
        "scorer": scorer,
        "k": len(idx),
        "candidates": len(poses),
        "candidate_indices": idx,
        "evaluations": int(best.evaluations),
        "seconds": round(float(best.seconds), 4),
        "stats": dict(getattr(best, "stats", None) or {}),
    }
    if runs > 1:
        prov["runs"] = runs
        prov["run_seeds"] = list(range(seed, seed + runs))
        prov["run_scores"] = run_scores
    summary = dict(prov, site=site.name, total_seconds=round(total_s, 4))
    return Placement(site, markers, prov), summary


__all__ = ["assign_tag_ids", "optimize_to_placement"]

"""The tasks of a declared experiment (one per engine, site, placement, filter and seed) and
their state in the run cache.  Its own module because both the study (:mod:`.study`) and its
summary (:mod:`.study_summary`) enumerate them."""

from __future__ import annotations

from runtime.compare.run_cache import RunCache, Task
from runtime.compare.study_design import Design


def main_tasks(d: Design, marker_keys: dict) -> list[Task]:
    return [
        Task(e, site, lab, marker_keys.get((site, lab), "unbuilt"), f, s, "main")
        for e in d.engines
        for site in d.sites
        for lab in d.placements
        for f in d.filters
        for s in range(d.seeds)
    ]


def held_out_tasks(d: Design, marker_keys: dict, cand: dict) -> list[Task]:
    h = d.held_out
    out = []
    for e in d.engines:
        for site in d.sites:
            for lab in (cand.get(site, "<candidate>"), "uniform"):
                for f in h.filters:
                    for s in range(h.seed0, h.seed0 + h.seeds):
                        key = marker_keys.get((site, lab), "unbuilt")
                        out.append(Task(e, site, lab, key, f, s, "held-out"))
    return out


class Census:
    """Each task's state in the cache: valid, stale, missing (a corrupt file raises)."""

    def __init__(self, cache: RunCache, fps: dict, tasks: list[Task]) -> None:
        self.valid: dict[Task, object] = {}
        self.stale: list[Task] = []
        self.missing: list[Task] = []
        for t in tasks:
            fp = fps.get((t.engine, t.site, t.filter))
            got = None if fp is None or t.marker_key == "unbuilt" else cache.read(t, fp)
            if got is None:
                self.missing.append(t)
            elif got.stale:
                self.stale.append(t)
            else:
                self.valid[t] = got

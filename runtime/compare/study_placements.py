"""The sites and placements of a declared experiment, built by library calls and kept in the
report folder (``sites/``, ``placements/<site>/<name>.yaml``, ``placements/<site>/scores.json``).

* a site is the bundled ECS one, or one made from a map and a route by
  :func:`placement.site_builder.build_site` (what ``robot-place site`` does);
* ``none`` has no markers; ``uniform`` is UP ranked by g' (``robot-place optimize -a up``);
  ``ALG-SCORER`` is ``robot-place optimize -a ALG --scorer SCORER`` with the design's ``k``,
  candidate fraction and (for the stochastic CD/HC/SA) the best of ``optimizer_runs`` seeded
  runs, through :func:`placement.optimized_placement.optimize_to_placement`;
* ``hc-sim`` is first-choice hill climbing on the sim score
  (:func:`runtime.compare.experiment.sim_hill_climb`) from the design's start placement, every
  evaluation M fast runs on the same seeds, with the design's sim filter.

A placement file already in the folder is reused when its recorded recipe is the one asked
for (optimizing is deterministic, and the hill climb costs minutes); every placement is then
scored by each of the design's scorers (``sim`` on its own seeds, never the runs' seeds).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from plumbing.atomic import atomic_write_text
from plumbing.errors import InputError
from runtime.compare.study_design import Design, SiteDecl, split_placement


def route_length(site) -> float:
    wp = np.asarray(site.waypoints, float)
    return float(np.sum(np.hypot(*np.diff(wp, axis=0).T)))


def build_sites(design: Design, out_dir: Path, say: Callable[[str], None]) -> dict:
    """Site name -> :class:`~placement.site.Site` (a made one saved under ``out_dir/sites``)."""
    from placement.site import load_site

    out = {}
    for name, decl in design.sites.items():
        out[name] = load_site(_site_path(name, decl, out_dir, say))
    return out


def _site_path(name: str, decl: SiteDecl, out_dir: Path, say) -> Path:
    from placement.bundled_maps import NAMES, ROUTES_DIR, bundled_map
    from placement.ecs import BUNDLED_DIR

    if decl.site is not None:
        return BUNDLED_DIR / "site.yaml" if decl.site == "ecs" else Path(decl.site)
    from placement.occupancy import OccupancyMap
    from placement.site_builder import build_site, read_route_csv

    map_path = bundled_map(decl.map) if decl.map in NAMES else Path(decl.map)
    route_path = Path(decl.route)
    if not route_path.is_file() and (ROUTES_DIR / f"{decl.route}.csv").is_file():
        route_path = ROUTES_DIR / f"{decl.route}.csv"
    target = out_dir / "sites" / f"{name}.yaml"
    occ = OccupancyMap.load(map_path)
    site = build_site(occ, read_route_csv(route_path), route_path, name)
    if target.is_file():
        from placement.site import load_site

        old = load_site(target)
        same = np.allclose(
            np.asarray(old.waypoints), np.asarray(site.waypoints)
        ) and np.array_equal(old.map.state, site.map.state)
        if same:
            return target
        say(f"site {name}: the map or route changed; writing {target} anew")
    target.parent.mkdir(parents=True, exist_ok=True)
    site.save(target)
    return target


def _recipe(design: Design, site_name: str, name: str, waypoints: int | None) -> dict:
    alg, scorer = split_placement(name)
    k = design.sites[site_name].k
    r: dict = {"placement": name, "algorithm": alg, "scorer": scorer}
    if alg == "none":
        return r
    r.update(k=k, sample=design.sample)
    if alg in ("cd", "hc", "sa"):
        r["runs"] = design.optimizer_runs
    if alg == "hc-sim":
        r.update(design.hc_sim.model_dump(), filter=design.sim.filter, waypoints=waypoints)
    return r


class _Problem:
    """The candidate poses and the placement problem of a site, made on first use (the
    visibility grids of a large real map take a while)."""

    def __init__(self, site, sample: float, say) -> None:
        self.site, self.sample, self.say = site, sample, say
        self._v = None

    def get(self):
        if self._v is None:
            from placement.candidates import find_candidates
            from placement.problem import make_problem

            self.say(f"site {self.site.name}: candidates ({self.sample:g}) and visibility ...")
            poses = find_candidates(self.site, self.sample)
            self._v = (poses, make_problem(self.site, poses))
        return self._v


def build_placements(
    design: Design,
    sites: dict,
    out_dir: Path,
    say: Callable[[str], None],
    jobs: int = 2,
    waypoints: int | None = None,
) -> dict:
    """``(site, name) -> Placement`` for every site and placement of the design (module doc)."""
    from placement.placement_file import Placement, load_placement

    out = {}
    for site_name, site in sites.items():
        pdir = out_dir / "placements" / site_name
        pdir.mkdir(parents=True, exist_ok=True)
        prob = _Problem(site, design.sample, say)
        order = sorted(design.placements, key=lambda n: n == "hc-sim")  # its start first
        for name in order:
            path = pdir / f"{name}.yaml"
            recipe = _recipe(design, site_name, name, waypoints)
            if path.is_file():
                pl = load_placement(path)
                if (pl.provenance or {}).get("recipe") == recipe:
                    out[(site_name, name)] = pl
                    continue
                say(f"{site_name}/{name}: recorded recipe differs; building it anew")
            alg, scorer = recipe["algorithm"], recipe["scorer"]
            if alg == "none":
                pl = Placement(site, [], {"algorithm": "none", "note": "control: no markers"})
            elif alg == "hc-sim":
                start = out[(site_name, design.hc_sim.start)]
                pl = _hc_sim(design, site, prob, start, say, jobs, waypoints)
            else:
                poses, problem = prob.get()
                runs = recipe.get("runs", 1)
                say(
                    f"{site_name}/{name}: {alg} k={recipe['k']} --scorer {scorer}"
                    + (f", best of {runs} runs" if runs > 1 else "")
                    + " ..."
                )
                pl, _ = optimize_to_placement_quiet(
                    problem, site, poses, alg, recipe["k"], runs, scorer, design.sample
                )
            pl.provenance = dict(pl.provenance or {}, recipe=recipe)
            pl.save(path)
            out[(site_name, name)] = load_placement(path)
    return out


def optimize_to_placement_quiet(problem, site, poses, alg, k, runs, scorer, sample):
    from placement.optimized_placement import optimize_to_placement

    if k > len(poses):
        raise InputError(
            "<design>", f"k={k} is more than the {len(poses)} candidates of site {site.name}", "k"
        )
    return optimize_to_placement(
        problem, site, poses, alg, k, 0, runs, scorer, {}, sample, None, progress=False
    )


def _hc_sim(design: Design, site, prob: _Problem, start, say, jobs: int, waypoints):
    from runtime.compare.experiment import _placement_from, sim_hill_climb
    from runtime.simscore import SimScorer

    poses, problem = prob.get()
    idx = (start.provenance or {}).get("candidate_indices")
    if not idx:
        raise InputError(
            start.path,
            "the hill climb's start has no candidate indices",
            "provenance.candidate_indices",
        )
    h = design.hc_sim
    say(
        f"{site.name}/hc-sim: {h.evaluations} sim-score evaluations x {h.runs} fast runs "
        f"from {design.hc_sim.start} ..."
    )
    sc = SimScorer(
        runs=h.runs, seed=h.seed0, workers=jobs, filter=design.sim.filter, route_limit=waypoints
    )
    try:
        best, score, accepted = sim_hill_climb(problem, [int(i) for i in idx], sc, h.evaluations)
    finally:
        sc.close()
    pl = _placement_from(problem, site, poses, best, score, h.evaluations, accepted, h.runs)
    pl.provenance.update(
        params={"start": h.start, "evaluations": h.evaluations, "accepted": accepted},
        scorer=f"sim ({design.sim.filter}, M={h.runs}, seeds {h.seed0}..)",
        sample_fraction=design.sample,
    )
    return pl


def score_placements(
    design: Design,
    placements: dict,
    out_dir: Path,
    code: str,
    say: Callable[[str], None],
    jobs: int = 2,
    waypoints: int | None = None,
) -> dict:
    """``(site, name) -> {scorer: value}``, kept in ``placements/<site>/scores.json`` per
    marker key and code fingerprint (the sim score is rerun when either changes)."""
    from runtime.compare.outcomes import marker_key
    from runtime.compare.scores import patch_scores, sim_score

    cheap = [s for s in design.scorers if s != "sim"]
    out: dict = {}
    sim_scorer = None
    try:
        for site_name in design.sites:
            path = out_dir / "placements" / site_name / "scores.json"
            old = _read_scores(path)
            new = {}
            for name in design.placements:
                pl = placements[(site_name, name)]
                key = {
                    "markers": marker_key(pl.markers),
                    "code": code,
                    "waypoints": waypoints,
                    "sim": design.sim.model_dump(),
                    "scorers": design.scorers,
                }
                hit = old.get(name)
                if hit and hit.get("key") == key:
                    new[name] = hit
                    continue
                say(f"scoring {site_name}/{name} ...")
                vals = patch_scores(pl, tuple(cheap))
                if "sim" in design.scorers:
                    if sim_scorer is None:
                        from runtime.simscore import SimScorer

                        sim_scorer = SimScorer(
                            runs=design.sim.runs,
                            seed=design.sim.seed0,
                            workers=jobs,
                            filter=design.sim.filter,
                            route_limit=waypoints,
                        )
                    v, _ = sim_score(pl, design.sim.runs, design.sim.seed0, scorer=sim_scorer)
                    vals["sim"] = v if math.isfinite(v) else None
                new[name] = {"key": key, "scores": vals}
                atomic_write_text(path, json.dumps(dict(old, **new), indent=1) + "\n")
            for name, v in new.items():
                out[(site_name, name)] = v["scores"]
    finally:
        if sim_scorer is not None:
            sim_scorer.close()
    return out


def _read_scores(path: Path) -> dict:
    if not path.is_file():
        return {}
    from plumbing.yaml_input import read_bounded

    try:
        data = json.loads(read_bounded(path, 1 << 20, "scores").decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as err:
        raise InputError(path, f"corrupt scores file ({str(err)[:120]}); delete it") from None
    if not isinstance(data, dict) or not all(isinstance(v, dict) for v in data.values()):
        raise InputError(path, "corrupt scores file (not a mapping of placements); delete it")
    return data


__all__ = ["build_placements", "build_sites", "route_length", "score_placements"]

"""Comparing placements by how the robot did: ``robot-place compare`` and ``experiment``.

* :mod:`.options` — the typed arguments of :func:`.comparison.compare` and
  :func:`.experiment.run_experiment`;
* :mod:`.comparison` — ``compare`` as a library call: runs grouped by placement, the report;
* :mod:`.runs` — the run rows of a comparison, from recordings or simulated runs;
* :mod:`.outcomes` — run rows from recordings, ``robot-run`` subprocesses, or the fast
  closed-loop simulator;
* :mod:`.scores` — every scorer's value for a placement;
* :mod:`.stats` — aggregates (Tables E.1–E.6), App. C whiskers, correlations, paired CIs;
* :mod:`.plots` — figs. 5.5 and 5.6;
* :mod:`.report` — Markdown + PNG + JSON;
* :mod:`.experiment` — the thesis experiment in simulation, and the goal test;
* :mod:`.study` — a declared experiment over several sites, filters and engines
  (``experiment --design``): :mod:`.study_design` (the design file), :mod:`.study_placements`
  (sites and placements by library calls), :mod:`.run_cache` and :mod:`.fingerprint` (one
  cached JSON per run, with the code and settings that made it), :mod:`.study_runs` (making
  the runs), :mod:`.study_stats`, :mod:`.study_summary` and :mod:`.study_report` (the report);
* :mod:`.commands` — the two subcommands (parsing and printing only), registered into
  ``robot-place`` through the ``rctag_robot.place_commands`` entry points.
"""

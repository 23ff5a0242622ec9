# The thesis filter's rows of the two-site design (runtime/compare/two_sites.yaml), alone:
# made again on 2026-12-25 after the mode search changed (mode_search: converged).
#   robot-place experiment --design docs/experiment/two-sites/thesis-converged/design.yaml \
#       --phase main --jobs 2 -o recordings/two-sites-thesis
# with the placements of recordings/two-sites copied into that directory first.
sites:
  ecs:
    site: ecs              # the bundled ECS site (placement/data/sites/ecs)
    k: 20
  aces:
    map: aces              # a bundled map name, or a ROS map_server YAML
    route: aces-u          # a bundled route name, or a CSV of x,y waypoints
    k: 24

# none | uniform (UP ranked by g') | ALG-SCORER (ALG: up, hc, sa, cd, gh; SCORER: any
# registered cheap scorer) | hc-sim (hill climbing on the sim score, from `hc_sim.start`)
placements: [none, uniform, cd-set, gh-set, gh-ekf-measured-waypoints, cd-ekf-measured-waypoints, hc-sim]
sample: 0.05               # candidate fraction (the bundled ECS placements' 5 %)
optimizer_runs: 10         # CD/HC/SA: the best of this many seeded runs (the bundled cd.yaml's 10)

filters: [thesis]
engines: [robot-run, fast]         # robot-run: the full simulator; fast: the fast engine
seeds: 20                  # paired run seeds 0..19: the same worlds for every placement

held_out:                  # the best cheap scorer's placement against uniform, fresh seeds
  seeds: 30
  seed0: 5000
  filters: [thesis]

scorers: [set, thesis-count, adjacent, max-patch, ekf, ekf-measured-waypoints, sim]   # correlated with the outcomes
# The new scorer of the goal |ρ| >= 0.8: the ekf model's statistic and sensor model picked on
# a calibration set of other placements and seeds (python -m runtime.compare.scorer_calibration;
# docs/experiment/two-sites.md, "a scorer model chosen on a calibration set").
goal_scorer: ekf-measured-waypoints

sim:                       # the simulation scorer: the fast engine with the default filter
  filter: range-bearing
  runs: 10                 # M for the scores in the report, seeds 1000..
  seed0: 1000
hc_sim:                    # hill climbing on the sim score
  start: uniform
  evaluations: 40
  runs: 8                  # M per evaluation, seeds 2000.. (common random numbers)
  seed0: 2000

# Wall seconds of one run, for the plan until the cache holds measured runs of its own: one
# full-route run of uniform with the range-bearing filter, seed 0, measured on the 2-core
# development machine while others worked on it (load ~3): robot-run --rerun off --no-frames
# ECS 29 s wall (34 s CPU), ACES 55 s (49 s CPU); fast engine ECS 10-20 s (9 s CPU), ACES
# 8-9 s (5 s CPU).
estimate_s:
  robot-run: {ecs: 30, aces: 55}
  fast: {ecs: 15, aces: 9}

AuboTrajectoryRandomCell-v0:
  policy: PlanLibrary (optimizers/library.py; stored plans, no learned weights)
  proposal: every stored plan scored on the new cell in one batch of episodes, the fastest feasible one
run:
  command: python benchmarks/run.py --only cells
  seed: 0
  steps: 0
  wall_s: 2124  # the 393 plans' own seconds, summed (two worker processes, sharing the machine)
  env_kwargs:
    action: modes
    num_via_points: 6
    modes_range: 2.5
    timing: min_feasible
    clearance_margin: 0.001
  plans:
    expert: the default pipeline, 6030 episodes a task, seed 0
    tasks: random_scenario(seed, 6, cell=True) seeds 0-399 (a side table, a wall half the time, boxes, cylinders, spheres)
    stored: 393 (6 with nothing feasible at 6,030 episodes, 1 where the direct cubic won)
    data: expert_plans.jsonl
  held_out: seeds 100000-100049 (benchmarks/results/cell_library.md)

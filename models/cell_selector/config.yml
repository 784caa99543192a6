AuboTrajectoryRandomCell-v0:
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
      pi:
      - 1024
      - 1024
      - 1024
      vf:
      - 64
    features_extractor_class: optimizers.task_features.TaskFeatures
  fit: binary cross-entropy of the logits on which stored plans are feasible
  epochs: 40
  batch_size: 256
  learning_rate: 0.001
run:
  command: aubo-kite train --select-from models/cell_library/expert_plans.jsonl --score-tasks
    8000 --workers 2 --out models/cell_selector --eval-tasks 50 --quiet
  seed: 0
  steps: 0
  wall_s: 881.1
  env_kwargs:
    action: modes
    num_via_points: 6
    modes_range: 2.5
    timing: min_feasible
    clearance_margin: 0.001
  plan_selector:
    plans: models/cell_library/expert_plans.jsonl (393 stored plans)
    tasks: random_scenario(seed, 6, cell=True) seeds 0-7999
    scores: 'scores/ (not kept in git: the command makes them)'

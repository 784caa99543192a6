AuboTrajectoryRandom-v0:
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
  command: aubo-kite train --select-from models/ppo_cloned/expert_plans.jsonl --score-tasks
    16000 --workers 2 --out models/plan_selector --eval-tasks 100 --quiet
  seed: 0
  steps: 0
  wall_s: 208.4
  env_kwargs:
    action: modes
    num_via_points: 6
    modes_range: 2.5
    timing: min_feasible
    clearance_margin: 0.001
  plan_selector:
    plans: models/ppo_cloned/expert_plans.jsonl (1011 stored plans)
    tasks: random_scenario seeds 0-15999
    scores: 'scores/ (not kept in git: the command makes them)'

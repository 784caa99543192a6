AuboTrajectoryRandom-v0:
  n_timesteps: 300000
  policy: MlpPolicy
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  learning_rate: 0.0003
  gamma: 0.0
  gae_lambda: 0.0
  ent_coef: 0.0
  policy_kwargs: dict(net_arch=[256, 256])
run:
  command: aubo-kite train --env AuboTrajectoryRandom-v0 --clone-tasks 1027 --workers
    2 --out models/ppo_cloned --eval-tasks 100 --quiet
  algo: ppo
  seed: 0
  steps: 0
  wall_s: 35.4
  env_kwargs:
    action: modes
    num_via_points: 6
    modes_range: 2.5
    timing: min_feasible
    clearance_margin: 0.001
  behaviour_cloning:
    expert: the default pipeline, 6030 episodes a task, seed 0
    tasks: random_scenario seeds 0-1026
    pairs: 1011
    data: expert_plans.jsonl

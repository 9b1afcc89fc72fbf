env:
  name: env3
  table:
    x_min: 0.0
    x_max: 1.0
    y_min: 0.0
    y_max: 0.8
    friction: 0.5
  hand:
    start:
    - 0.5
    - 0.08
    - 0.0
    boxes:
    - - 0.0
      - 0.0
      - 0.13
      - 0.03
    - - -0.055
      - 0.0325
      - 0.02
      - 0.035
    - - 0.055
      - 0.0325
      - 0.02
      - 0.035
    mass: 1.0
    friction: 0.5
  cubes:
    size: 0.08
    mass: 0.3
    friction: 0.5
    target:
    - 0.5
    - 0.2
    - 0.0
    others:
    - - 0.3
      - 0.28
      - 0.3
    - - 0.74
      - 0.6
      - -0.2
  walls:
  - - 0.47
    - 0.42
    - 0.7
    - 0.08
    - 0.0
  start_noise:
    position: 0.02
    yaw: 0.2
  goal:
    position:
    - 0.5
    - 0.64
    radius: 0.05
  horizon: 150
  control_dt: 0.1
  action_limits:
  - 0.25
  - 0.25
  - 2.5
  physics:
    timestep: 0.002
    kv:
    - 200.0
    - 200.0
    - 2.0
    force_factor: 6.0
    hand_armature: 0.01
    hand_height: 0.06
    threads: 1
  randomisation:
    enabled: true
    mass_std: 2.0
    friction_std: 2.0
    min_fraction: 0.05
  obs_noise:
    enabled: false
    position: 0.01
    yaw: 0.1
  obs_velocities: true
planner:
  contact: quasistatic
  algorithm: kpiece
  time_limit: 300.0
  goal_bias: 0.05
  goal_fraction: 0.5
  clearance: 0.02
  rim: false
  shortcut: true
  min_control_steps: 1
  max_control_steps: 10
  substeps: 10
  target_weight: 10.0
  cell_target: 0.04
  cell_hand: 0.08
  syclop_grid: 10
  progress_period: 1.0
  attempts: 1
  select: steps
  progress_fraction: 0.25
reset:
  alpha: 0.5
  plan: benchmarks/results/env3_plan_select_08715af/s1/plan.npz
  uniform: 0.0
  optimal: 0.0
  plan_sampling: frontier
  frontier_floor: 0.2
  frontier_bandwidth: 3.0
  frontier_memory: 500.0
agent:
  hidden: 256
  layers: 3
  lr_actor: 0.001
  lr_critic: 0.001
  batch_size: 256
  gamma: null
  polyak: 0.95
  action_l2: 0.05
  noise_std: 0.2
  random_eps: 0.3
  her_k: 4
  norm_clip: 5.0
  buffer_size: 1000000
  n_step: 5
  update: fused
  compile: false
train:
  episodes: 5000
  num_envs: 2
  updates_per_cycle: 40
  eval_every: 100
  eval_episodes: 20
  eval_num_envs: 20
  final_eval_episodes: 100
  final_eval_seed: 1000
  checkpoint_every: 500
  record_rollouts: 3
  torch_threads: 1
  device: cpu
  seed_update: auto
  resume: false
  resume_from: null
  auto_resume: true
  export_onnx: true
seed: 2
seeds: null
cache_dir: outputs/plan_cache
serve: false
progress: false

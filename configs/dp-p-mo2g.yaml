# Table 2's DP (diffusion policy) baseline on CompILE P-MO2G (partial observability) (issue 33), as the paper built it: the grid flattened into
# a 1-D vector, a diffusers UNet1DModel denoising the next 16 moves
# (film_pip/planners/diffusion_1d.py), DDIM as PIP, on every state of the expert rollouts that the
# offline-RL baselines use (the episodes and seed of configs/compile-p-mo2g.yaml).
# The "strong" network is this config's; the paper-like small one: planner.size=paper.
# Train: film-pip train configs/dp-p-mo2g.yaml  (at most 30 min on 2 CPU cores; it writes runs/dp-p-mo2g/final, which is
# the shipped builtin:dp-p-mo2g)
# Evaluate: film-pip eval configs/dp-p-mo2g.yaml --episodes E.jsonl --output R.jsonl
base: compile-p-mo2g.yaml
planner:
  type: dp
  checkpoint: builtin:dp-p-mo2g
  size: strong
  horizon: 16
  num_inference_steps: 5
onthefly:
  # a move into a known obstacle is refused, counted, and the plan is made again, from fresh noise
  retries: 2
train:
  output_dir: runs/dp-p-mo2g
  max_steps: 2500
  batch_size: 64
  learning_rate: 0.001
  warmup_steps: 100
  ema_decay: 0.995
  num_threads: 2
  checkpoint_every: 500
  eval_every: 1000
  eval_episodes: 128

# Table 3's DD row on the Kuka world (issue 33): a decision diffuser over the next 8 states of the cubes
# (film_pip/planners/pick_place_dd.py; a diffusers UNet1DModel, DDIM as PIP), its move read by an
# inverse-dynamics network, on the canvas's label ids and the one-hot constraint tokens that the BC, CQL and
# one-hot PIP rows read. Same data as configs/kuka-cql.yaml: 12000 episodes drawn as kuka-onehot-ft1's, with
# the expert's way back after one wrong move.
# The "strong" network is this config's; the paper's appendix size: planner.size=paper.
# Train: film-pip train configs/kuka-dd.yaml  (at most 30 min on 2 CPU cores; it writes runs/kuka-dd/final, which is
# the shipped builtin:kuka-dd)
# Evaluate: film-pip eval configs/kuka-dd.yaml --episodes E.jsonl --output R.jsonl (world.task=rearrange for the other task)
base: kuka-cql.yaml
planner:
  type: pick_place_dd
  checkpoint: builtin:kuka-dd
  size: strong
  horizon: 8
  num_inference_steps: 5
train:
  output_dir: runs/kuka-dd
  max_steps: 3000
  batch_size: 64
  learning_rate: 0.001
  warmup_steps: 100
  ema_decay: 0.995
  num_threads: 2
  checkpoint_every: 500
  eval_every: 1000
  eval_episodes: 16

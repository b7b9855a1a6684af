# ALFRED navigation at map level (DESIGN.md 6.3) with the PIP planner in the FILM slot.
# FILM's 240 x 240 maps are pooled x5 to the 48 x 48, 25 cm canvas; world.observability=full switches.
world:
  type: alfred_nav
  alfred_root: null  # ../shared/alfred beside the checkout
  observability: partial
  goal_sigma: 2.0
  eval_split: valid_seen
planner:
  type: pip
  checkpoint: builtin:alfred-nav
  num_inference_steps: 5
  scheduler: ddim
text_encoder:
  type: minilm
model:
  block_out_channels: [32, 64, 128]
  # no attention at 48 x 48: cross-attention at 24 x 24 and 12 x 12 keeps a CPU step affordable
  down_block_types: [DownBlock2D, CrossAttnDownBlock2D, CrossAttnDownBlock2D]
  up_block_types: [CrossAttnUpBlock2D, CrossAttnUpBlock2D, UpBlock2D]
  layers_per_block: 1
  prediction_type: sample
data:
  episodes: 12000
  seed: 1
  states_per_episode: 3
train:
  output_dir: runs/alfred-nav
  max_steps: 1500
  batch_size: 32
  learning_rate: 0.001
  warmup_steps: 100
  ema_decay: 0.995
  positive_weight: 4.0
  checkpoint_every: 100
  eval_every: 500
  eval_episodes: 64

# Kuka block stacking (docs/worlds.md, paper Table 3) with PIP on one-hot constraints.
# Evaluate: film-pip eval configs/kuka-stack-onehot.yaml --episodes E.jsonl --output R.jsonl
# Train kuka-onehot, the base (both tasks, both modes): film-pip train configs/kuka-stack-onehot.yaml; the
# shipped kuka-onehot-ft1 it evaluates is kuka-onehot fine-tuned by configs/kuka-onehot-ft1.yaml
world:
  type: kuka
  task: stack
  mode: multi
  instructions: onehot
planner:
  type: pip
  checkpoint: builtin:kuka-onehot-ft1
  num_inference_steps: 5
  scheduler: ddim
text_encoder:
  type: onehot
  vocabulary: [free, red cube, green cube, blue cube, yellow cube, redongreen, redonblue, redonyellow, greenonred, greenonblue, greenonyellow, blueonred, blueongreen, blueonyellow, yellowonred, yellowongreen, yellowonblue]
model:
  block_out_channels: [32, 64, 64]
  # attention only at 12 x 12 and 6 x 6 (5 cm and 10 cm cells): a cube is 2 x 2 cells
  down_block_types: [DownBlock2D, CrossAttnDownBlock2D, CrossAttnDownBlock2D]
  up_block_types: [CrossAttnUpBlock2D, CrossAttnUpBlock2D, UpBlock2D]
  layers_per_block: 1
  canvas_channels: 16
  prediction_type: sample
  # the instruction's mean token also scales and shifts every ResNet block: without it (and the
  # token scale) the plans ignored the instruction after 1500 steps
  text_film: true
  # one-hot tokens have unit norm: sqrt(18) puts them at unit RMS per channel, like the canvas
  token_scale: 4.24
data:
  episodes: 6000
  seed: 1
train:
  output_dir: runs/kuka-onehot
  max_steps: 2500
  batch_size: 32
  learning_rate: 0.001
  warmup_steps: 100
  ema_decay: 0.995
  positive_weight: 4.0
  # the next move is decided at the first step, from pure noise: the noisiest 5 % of the timesteps
  # drawn 100 times as often took multi stack from 42.7 to 91.7 % satisfied after 2500 steps
  timestep_bias: later
  timestep_bias_multiplier: 100
  timestep_bias_portion: 0.05
  checkpoint_every: 100
  eval_every: 500
  eval_episodes: 32

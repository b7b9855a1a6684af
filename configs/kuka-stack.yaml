# Kuka block stacking (docs/worlds.md, paper Table 3) with PIP on simple instructions ("SI").
# Evaluate: film-pip eval configs/kuka-stack.yaml --episodes E.jsonl --output R.jsonl
# Train kuka-si, the base (both tasks, both modes): film-pip train configs/kuka-stack.yaml; the shipped
# kuka-si-ft3 it evaluates is kuka-si fine-tuned three times, by configs/kuka-si-ft1.yaml, kuka-si-ft2.yaml
# and kuka-si-ft3.yaml
world:
  type: kuka
  task: stack
  mode: multi
  instructions: language
  # of two ready pairs the expert takes the one listed first: the sentences' order is in their tokens,
  # and with the colour rule instead multi rearrange fell from 55.0 to 34.5 % satisfied
  expert_order: listed
planner:
  type: pip
  checkpoint: builtin:kuka-si-ft3
  num_inference_steps: 5
  scheduler: ddim
text_encoder:
  type: minilm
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
  # the sentences share most of their MiniLM embedding (pooled cosine 0.95 between two colours);
  # minus the mean training token it is 0.34, and x3 puts the rest at unit RMS, like the canvas
  token_center: true
  # the same for the canvas: the four 'X cube' label embeddings have cosine 0.79 to each other
  label_center: true
  token_scale: 3.0
data:
  episodes: 6000
  seed: 1
train:
  output_dir: runs/kuka-si
  max_steps: 6000
  batch_size: 32
  learning_rate: 0.001
  warmup_steps: 100
  ema_decay: 0.995
  positive_weight: 4.0
  # the plan is decided at the first step, from pure noise; drawn uniformly, the noisy plan shows
  # the path at most timesteps and the sentences were never grounded (8 in 50 moves right after 2500
  # steps). The noisiest 5 % drawn 20 times as often after 300 steps of the one-pass regression from
  # zeros: 99 % right after 600 single-mode steps (x100 without the warm-up: 87 %)
  regression_warmup_steps: 300
  timestep_bias: later
  timestep_bias_multiplier: 20
  timestep_bias_portion: 0.05
  checkpoint_every: 100
  eval_every: 500
  eval_episodes: 32

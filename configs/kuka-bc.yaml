# The BC baseline of Table 3 (issue 5): the same UNet, canvas and one-hot constraints as
# kuka-stack-onehot.yaml, trained to regress the expert's plan in one pass (no diffusion).
# Evaluate: film-pip eval configs/kuka-bc.yaml --episodes E.jsonl --output R.jsonl (world.task=rearrange for the other task)
# Train kuka-bc, the base (both tasks, both modes): film-pip train configs/kuka-bc.yaml; the shipped
# kuka-bc-ft1 it evaluates is kuka-bc fine-tuned by configs/kuka-bc-ft1.yaml, on the data kuka-onehot-ft1 saw
world:
  type: kuka
  task: stack
  mode: multi
  instructions: onehot
planner:
  type: pip
  checkpoint: builtin:kuka-bc-ft1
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
  objective: regression
  # one-hot tokens have unit norm: sqrt(18) puts them at unit RMS per channel, like the canvas
  token_scale: 4.24
data:
  episodes: 6000
  seed: 1
train:
  output_dir: runs/kuka-bc
  max_steps: 1500
  batch_size: 32
  learning_rate: 0.001
  warmup_steps: 100
  ema_decay: 0.995
  positive_weight: 4.0
  checkpoint_every: 100
  eval_every: 500
  eval_episodes: 32

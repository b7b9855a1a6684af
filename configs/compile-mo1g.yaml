# CompILE MO1G (docs/worlds.md): train with `film-pip train configs/compile-mo1g.yaml`,
# evaluate with `film-pip eval configs/compile-mo1g.yaml --episodes E.jsonl --output R.jsonl`.
world:
  type: compile
  setting: mo1g
  size: [16, 16]
  obstacles_first: true
  max_steps: 64
planner:
  type: pip
  checkpoint: builtin:compile-mo1g
  num_inference_steps: 5
  scheduler: ddim
  warm_start: false
text_encoder:
  type: minilm
model:
  block_out_channels: [32, 64, 128]
  layers_per_block: 1
  prediction_type: sample
onthefly:
  replan_every: 4
  trigger: always
eval:
  batch_size: 64
data:
  episodes: 24000
  seed: 1
  states_per_episode: 1
  phrasings: train
train:
  output_dir: runs/compile-mo1g
  max_steps: 1500
  batch_size: 64
  learning_rate: 0.001
  warmup_steps: 100
  ema_decay: 0.995
  positive_weight: 4.0
  checkpoint_every: 100
  eval_every: 250
  eval_episodes: 128

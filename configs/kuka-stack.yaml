# Kuka block stacking (docs/worlds.md, paper Table 3) with PIP on language: the shipped
# builtin:kuka-language, trained from scratch by one command (issue 28). Two stages in one run
# (film_pip/training.py):
#   1. the phrasing reader learns to write, for each sentence said, the canonical sentence of the same
#      constraint ("Stack X cube on top of Y cube."), from sentences of the instruction grammar
#      (adapters/kuka/grammar.py, which never says a sentence of an evaluation set) and the templates;
#   2. a new UNet learns to plan from MiniLM's contextual token states of the canonical phrasing,
#      centred and whitened (model.token_whiten).
# Train: film-pip train configs/kuka-stack.yaml  (60 min on 2 CPU cores: 1.5 min of data, 6.2 min for the
#   reader, 50.5 min for 6500 UNet steps and 11 evaluations; the learning curve is in benchmarks/NOTES.md, "Language that
#   generalises")
# Evaluate: film-pip eval configs/kuka-stack.yaml --episodes E.jsonl --output R.jsonl
#   (each episode is played with its own task and mode, simple instructions or any phrasing)
world:
  type: kuka
  # the learning curve's cell, the hardest one (training draws every cell: train_tasks, train_modes);
  # an episode file is played with each episode's own task and mode
  task: rearrange
  mode: multi
  instructions: language
  # of two ready pairs the expert takes the one listed first: the sentences' order is in their tokens,
  # and with the colour rule instead multi rearrange fell from 55.0 to 34.5 % satisfied
  expert_order: listed
  # of every 9 training episodes 4 are multi rearrange, 2 multi stack, 2 single rearrange and 1 single
  # stack: multi rearrange was the cell furthest under target for every SI planner (NOTES)
  train_tasks: [stack, rearrange, rearrange]
  train_modes: [single, multi, multi]
  # the learning curve reads the templates and the dev paraphrases (never reported)
  eval_instructions: [simple, dev]
planner:
  type: pip
  # what film-pip train configs/kuka-stack.yaml writes to runs/kuka-language/final
  checkpoint: builtin:kuka-language
  num_inference_steps: 5
  scheduler: ddim
text_encoder:
  type: minilm
  # three grammar sentences can pass 48 tokens; the templates' states are the same at any length
  max_length: 128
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
  # minus the mean token (of the canonical phrasings the UNet reads) it is 0.34, and x3 puts the rest at
  # unit RMS, like the canvas
  token_center: true
  # and whitened over those tokens (ridge 1 % of the largest variance): what tells the colours apart goes
  # from 14 to 47 % of the centred energy, and the UNet grounds the phrasing about 2000 steps sooner
  # (43.8 % of the learning curve's episodes at step 1950, where the centred-only runs stood at 25 %)
  token_whiten: 0.01
  # the same for the canvas: the four 'X cube' label embeddings have cosine 0.79 to each other
  label_center: true
  token_scale: 3.0
  phrasing_reader_layers: 2
  phrasing_reader_width: 256
  phrasing_reader_heads: 4
data:
  episodes: 16000
  seed: 11
  # the share of episodes whose instruction the grammar says (the others: the templates)
  instruction_grammar: 0.8
train:
  output_dir: runs/kuka-language
  num_threads: 2
  # stage 1: the reader (100 % of 735 held-out grammar sentences written right from step 960 of 1200)
  phrasing_reader_steps: 1200
  phrasing_reader_batch_size: 64
  phrasing_reader_learning_rate: 0.0005
  # stage 2: the UNet, on the reader's writing
  max_steps: 6500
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
  eval_every: 650
  eval_episodes: 24

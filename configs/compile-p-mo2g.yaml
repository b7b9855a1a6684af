# CompILE P-MO2G (docs/worlds.md): partially observable, two goals, on-the-fly replanning.
world:
  type: compile
  setting: p-mo2g
  size: [16, 16]
  obstacles_first: true
  view_radius: 6
  max_steps: 64
  goal_sigma: 1.5
  # the agent's trail on the canvas: without it, one cell from the reference, the planner cannot
  # tell whether it has been there (measured: 18 % of episodes skipped the reference)
  mark_visited: true
planner:
  type: pip
  checkpoint: builtin:compile-p-mo2g
  num_inference_steps: 5
  scheduler: ddim
  warm_start: false  # under the changed trigger warm starts save almost nothing (Table 5: 10.2 vs 10.5 calls)
  warm_strength: 0.4
  # walk a joined painted path in order: the U-turn to the reference paints a 2 x 2 block that the
  # cheapest route cuts (measured on 256 episodes of seed 202: path F1 94.8 -> 95.7)
  psi_follow_paint: true
text_encoder:
  type: minilm
model:
  block_out_channels: [32, 64, 128]
  layers_per_block: 1
  prediction_type: sample
onthefly:
  replan_every: 1
  trigger: changed
  retries: 6  # fresh samples from noise when a plan gives no move (measured: 91.4 -> 94.5 % SR)
eval:
  batch_size: 64
data:
  episodes: 12000
  seed: 2
  states_per_episode: 3
  offpath_states: 2  # short random detours off the expert path, labelled from there
  phrasings: train
train:
  output_dir: runs/compile-p-mo2g
  # curriculum: start from the shipped MO1G planner, which already grounds "go to the X" among up to
  # 8 objects (measured: 100 % vs 93 % executed SR at step 300 against training from scratch)
  init_from: builtin:compile-mo1g
  max_steps: 1500
  batch_size: 64
  learning_rate: 0.001
  warmup_steps: 100
  ema_decay: 0.995
  positive_weight: 4.0
  checkpoint_every: 100
  eval_every: 300
  eval_episodes: 128

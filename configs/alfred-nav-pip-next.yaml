# ALFRED navigation at map level (docs/worlds.md) with the PIP planner in the FILM slot, reading the
# description of the step after the walk too (what the agent will act on, and where; world.next_step_instruction).
# Otherwise configs/alfred-nav-pip.yaml's recipe.
# FILM's 240 x 240 maps are pooled x5 to the 48 x 48, 25 cm canvas; world.observability=full switches.
world:
  type: alfred_nav
  alfred_root: null  # $FILM_PIP_ALFRED_ROOT, else shared/alfred next to the checkout's folder
  observability: partial
  goal_sigma: 2.0
  next_step_instruction: true
  # the goal channel marks the target object, so it grounds the instruction in one instance; where
  # to stand is the nearest pose that reaches the instance it chose (world.arrival; measured against
  # marking the expert's stop cell: see RESULTS)
  goal_at: object
  # psi's last leg stops within 1.25 m of the instance the goal channel chose; the other instances it
  # weighs count as reached out to the 1.5 m success radius (chosen on the holdout: see RESULTS)
  arrival:
    hedge_reach_m: 1.5
  # the learning curve watches train-split floor plans kept out of training (two of each room
  # type), so that the step count is chosen without the valid splits
  holdout_floor_plans: [FloorPlan2, FloorPlan20, FloorPlan205, FloorPlan224, FloorPlan305, FloorPlan318,
                        FloorPlan405, FloorPlan420]
  eval_split: holdout
planner:
  type: pip
  checkpoint: builtin:alfred-nav-next
  num_inference_steps: 5
  scheduler: ddim
text_encoder:
  type: minilm
  max_length: 80  # the three texts: 78 word pieces at most on valid_unseen (two: 55)
model:
  block_out_channels: [32, 64, 96]
  # attention only at 12 x 12 (1 m cells): success is within 1.5 m, so grounding at that
  # resolution suffices, and a 2-core step drops from 2.4 s to 1.4 s (batch 32)
  down_block_types: [DownBlock2D, DownBlock2D, CrossAttnDownBlock2D]
  up_block_types: [CrossAttnUpBlock2D, UpBlock2D, UpBlock2D]
  layers_per_block: 1
  canvas_channels: 32  # a learned projection of the 384-wide label table, before the gather
  prediction_type: sample
data:
  episodes: 12000
  seed: 1
  states_per_episode: 3
train:
  output_dir: runs/alfred-nav-next
  # chosen on the holdout: a 1000-step run of this recipe scored 63.3 / 65.6 / 71.1 / 66.4 % SR
  # there at steps 250 / 500 / 750 / 1000 (benchmarks/results/train-logs/alfred-nav-holdout.jsonl)
  max_steps: 750
  batch_size: 32
  learning_rate: 0.001
  warmup_steps: 100
  ema_decay: 0.995
  positive_weight: 4.0
  checkpoint_every: 100
  eval_every: 250
  eval_episodes: 128

# ALFRED navigation at map level (docs/worlds.md) with the PIP planner in the FILM slot, on canvases turned
# to the heading the instruction was given in (builtin:alfred-nav-instruction; alfred-nav-pip.yaml is the
# default map-frame checkpoint).
# FILM's 240 x 240 maps are pooled x5 to the 48 x 48, 25 cm canvas; world.observability=full switches.
world:
  type: alfred_nav
  alfred_root: null  # $FILM_PIP_ALFRED_ROOT, else shared/alfred next to the checkout's folder
  observability: partial
  goal_sigma: 2.0
  # the goal channel marks the target object, so it grounds the instruction in one instance; where
  # to stand is the nearest pose that reaches the instance it chose (world.arrival; measured against
  # marking the expert's stop cell: see RESULTS)
  goal_at: object
  # psi's last leg stops within 1.25 m of the instance the goal channel chose; the other instances it
  # weighs count as reached out to the 1.5 m success radius (chosen on the holdout: see RESULTS)
  arrival:
    hedge_reach_m: 1.5
  # canvases turned so that the agent faces up as it did when given the instruction: "turn left",
  # "on your right" then always mean one side of the canvas
  canvas_frame: instruction
  # the learning curve watches train-split floor plans kept out of training (two of each room
  # type), so that the step count is chosen without the valid splits
  holdout_floor_plans: [FloorPlan2, FloorPlan20, FloorPlan205, FloorPlan224, FloorPlan305, FloorPlan318,
                        FloorPlan405, FloorPlan420]
  eval_split: holdout
planner:
  type: pip
  checkpoint: builtin:alfred-nav-instruction
  num_inference_steps: 5
  scheduler: ddim
text_encoder:
  type: minilm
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
  output_dir: runs/alfred-nav-instruction
  max_steps: 1000
  batch_size: 32
  learning_rate: 0.001
  warmup_steps: 100
  ema_decay: 0.995
  positive_weight: 4.0
  checkpoint_every: 100
  eval_every: 500
  eval_episodes: 128

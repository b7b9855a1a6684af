# The full agent live in pybullet replicas of ALFRED floor plans (docs/architecture.md, docs/formats.md): render -> perceive ->
# map -> plan (PIP in the FILM slot) -> act, replanning on the fly, under the map-level rules of docs/worlds.md.
#   film-pip episodes alfred --split valid_unseen > vu.jsonl
#   film-pip eval configs/replica-pip.yaml --episodes vu.jsonl --output res.jsonl
# configs/replica-fmm.yaml is the same agent with FILM's Fast Marching.
world:
  type: replica
  alfred_root: null  # $FILM_PIP_ALFRED_ROOT, else shared/alfred next to the checkout's folder
  detector:
    type: replay  # ground-truth segmentation of the recording (FILM's GT perception setting)
  depth:
    type: sensor
  mapping:
    band: [0.15, 1.8]
    voxel: 0.025
    max_range: 5.0
planner:
  type: pip
  checkpoint: builtin:alfred-nav
  num_inference_steps: 5
  scheduler: ddim

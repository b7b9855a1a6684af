# The full agent live in pybullet replicas of ALFRED floor plans (docs/architecture.md, docs/formats.md): render -> perceive ->
# map -> plan (FILM's Fast Marching) -> act, replanning on the fly, under the map-level rules of docs/worlds.md.
#   film-pip episodes alfred --split valid_unseen > vu.jsonl
#   film-pip eval configs/replica-fmm.yaml --episodes vu.jsonl --output res.jsonl
# The baseline of configs/replica-pip.yaml: the same world, perception and mapping, only the planner differs.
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
  type: film_fmm  # the FILM-style Fast Marching (improved; film_exact is FILM's own) on the 240 x 240 map, with FILM's random exploration goals
  exploration: random
  random_goal_every: 25

#!/usr/bin/env bash
# Trains the Table 2 ablations (PIP - g, PIP - o) and the rejected epsilon-prediction recipe.
# Each is the shipped config plus overrides; the step budget is smaller than the shipped
# checkpoints' to fit this 2-core CPU (RESULTS.md states it beside every figure).
# The P-MO2G ablations train from scratch: their networks differ from the MO1G one that the
# shipped P-MO2G config starts from (train.init_from).
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${STEPS:-750}
for setting in mo1g p-mo2g; do
  film-pip train configs/compile-$setting.yaml model.goal_channel=false \
    train.output_dir=runs/compile-$setting-no-g train.max_steps=$steps train.eval_every=250 train.init_from=null
  film-pip train configs/compile-$setting.yaml model.map_input=vector \
    train.output_dir=runs/compile-$setting-no-o train.max_steps=$steps train.eval_every=250 train.init_from=null
done
# the paper's recipe, rejected here: epsilon prediction at lr 2e-4
film-pip train configs/compile-mo1g.yaml model.prediction_type=epsilon train.learning_rate=0.0002 \
  train.output_dir=runs/compile-mo1g-epsilon train.max_steps=$steps train.eval_every=250

#!/usr/bin/env bash
# Trains the Table 2 ablations (PIP - g, PIP - o), the rejected epsilon-prediction recipe and
# ALFRED's PIP - g. COMPILE_SETTINGS="" ALFRED=1 runs only the last one.
# Each is the shipped config plus overrides; the step budget is smaller than the shipped
# checkpoints' to fit this 2-core CPU (RESULTS.md states it beside every figure).
# The P-MO2G ablations train from scratch: their networks differ from the MO1G one that the
# shipped P-MO2G config starts from (train.init_from).
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${STEPS:-750}
compile_settings=${COMPILE_SETTINGS-mo1g p-mo2g}  # set but empty: no CompILE runs
for setting in $compile_settings; do
  film-pip train configs/compile-$setting.yaml model.goal_channel=false \
    train.output_dir=runs/compile-$setting-no-g train.max_steps=$steps train.eval_every=250 train.init_from=null
  film-pip train configs/compile-$setting.yaml model.map_input=vector \
    train.output_dir=runs/compile-$setting-no-o train.max_steps=$steps train.eval_every=250 train.init_from=null
done
# the paper's recipe, rejected here: epsilon prediction at lr 2e-4
[ -z "$compile_settings" ] || film-pip train configs/compile-mo1g.yaml model.prediction_type=epsilon train.learning_rate=0.0002 \
  train.output_dir=runs/compile-mo1g-epsilon train.max_steps=$steps train.eval_every=250
# ALFRED navigation, PIP - g (Table 1): the shipped alfred-nav config without the goal channel, at a
# quarter of its steps; it shares the shipped run's cached training states (same world and data sections)
if [ "${ALFRED:-1}" = 1 ]; then
  mkdir -p runs/alfred-nav-no-g
  [ -e runs/alfred-nav-no-g/dataset ] || [ ! -d runs/alfred-nav/dataset ] || ln -s ../alfred-nav/dataset runs/alfred-nav-no-g/dataset
  film-pip train configs/alfred-nav-pip.yaml model.goal_channel=false \
    train.output_dir=runs/alfred-nav-no-g train.max_steps=${ALFRED_STEPS:-500} train.eval_every=0
fi

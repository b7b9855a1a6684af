# Kuka with language (issue 28): the SI planner (builtin:kuka-si-ft3, trained on the two templates only)
# reads any phrasing through a phrasing reader. The reader reads MiniLM's contextual token states of
# each sentence said and writes the canonical sentence of the same constraint ("Stack X cube on top of Y
# cube."); the SI planner reads MiniLM's states of what was written (film_pip/models/modeling_phrasing.py).
# It is trained on sentences of the instruction grammar (adapters/kuka/grammar.py, which never says a
# sentence of an evaluation set) and on the templates; the UNet is not trained again. Trains in 22.5 min
# on 2 CPU cores (16 min the reader, the rest building and encoding the data), given kuka-si-ft3.
# Table 3 (RESULTS), CI set, seed 500: 99.67 / 100 / 100 / 99.5 % satisfied (single stack, single
# rearrange, multi stack, multi rearrange); seed 600: 100 in every cell.
# Train: film-pip train configs/kuka-language.yaml
# Evaluate: film-pip eval configs/kuka-language.yaml world.task=T world.mode=M --episodes E.jsonl --output R.jsonl
base: kuka-stack.yaml
planner:
  # film-pip train configs/kuka-language.yaml writes runs/kuka-language/final
  checkpoint: builtin:kuka-language
world:
  # the learning curve's cell, the hardest one: evaluation plays each episode's own task and mode
  task: rearrange
  mode: multi
  # the templates and the dev paraphrases (never reported)
  eval_instructions: [simple, dev]
text_encoder:
  type: minilm
  # three grammar sentences can pass 48 tokens; the templates' states are the same at any length
  max_length: 128
model:
  phrasing_reader_layers: 2
  phrasing_reader_width: 256
  phrasing_reader_heads: 4
data:
  episodes: 12000
  seed: 11
  instruction_grammar: 0.8
train:
  output_dir: runs/kuka-language
  init_from: builtin:kuka-si-ft3
  # the UNet keeps the SI planner's weights: only the phrasing reader trains
  max_steps: 0
  phrasing_reader_steps: 3000
  phrasing_reader_batch_size: 64
  phrasing_reader_learning_rate: 0.0005
  num_threads: 2
  eval_every: 1
  eval_episodes: 24

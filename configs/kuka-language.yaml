# IN PROGRESS, no shipped checkpoint yet (issue 28): PIP trained from scratch on sentences drawn from the
# instruction grammar (adapters/kuka/grammar.py) beside the two templates, read by MiniLM's contextual
# token states and a two-layer text reader before the cross-attention (docs/language.md). The three runs
# so far are rejected (benchmarks/NOTES.md, "Language that generalises"); this is the recipe of the next.
# Train: film-pip train configs/kuka-language.yaml
base: kuka-stack.yaml
planner:
  checkpoint: runs/kuka-language/final
world:
  task: rearrange
  train_tasks: [stack, rearrange, rearrange]
  train_modes: [single, multi, multi]
  # the learning curve: the templates and the dev paraphrases (never reported)
  eval_instructions: [simple, dev]
text_encoder:
  type: minilm
  # three grammar sentences can pass 48 tokens
  max_length: 96
model:
  text_reader_layers: 2
  text_reader_width: 128
data:
  episodes: 12000
  seed: 11
  instruction_grammar: 0.75
train:
  output_dir: runs/kuka-language
  # end to end, the reader had not grounded the roles after 3000 steps (25 % satisfied on multi
  # rearrange at steps 2000 and 3000); taught the colour words' roles first, it starts from them
  reader_pretrain_steps: 1500
  max_steps: 3000
  num_threads: 2
  eval_every: 1000
  eval_episodes: 24

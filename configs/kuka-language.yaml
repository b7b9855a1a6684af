# IN PROGRESS, no shipped checkpoint (issue 28): PIP trained from scratch on sentences drawn from the
# instruction grammar (adapters/kuka/grammar.py) beside the two templates, read through MiniLM's
# contextual token states, centred and scaled as for the templates (docs/language.md), with a first
# stage on single-mode episodes (train.stages). Not good enough yet: 27 % satisfied on multi rearrange
# after the single-mode stage, 17 % at step 3000 of the full mix, where it was stopped
# (benchmarks/NOTES.md, "Language that generalises", has every run).
# Train: film-pip train configs/kuka-language.yaml
base: kuka-stack.yaml
planner:
  checkpoint: runs/kuka-language/final
world:
  # evaluation plays each episode's own task; this one is the learning curve's, the hardest cell
  task: rearrange
  train_tasks: [stack, rearrange, rearrange]
  train_modes: [single, multi, multi]
  # the learning curve: the templates and the dev paraphrases (never reported)
  eval_instructions: [simple, dev]
text_encoder:
  type: minilm
  # three grammar sentences can pass 48 tokens
  max_length: 96
data:
  episodes: 12000
  seed: 11
  instruction_grammar: 0.75
train:
  output_dir: runs/kuka-language
  max_steps: 6000
  # single mode first: on the full mix from the start the sentences were not grounded by step 3000
  # (first moves at chance), on single mode alone 600 steps grounded them (NOTES)
  stages:
    - steps: 1500
      world: {train_modes: [single], train_tasks: [stack, rearrange]}
      data: {episodes: 6000, seed: 21}
  num_threads: 2
  eval_every: 750
  eval_episodes: 24

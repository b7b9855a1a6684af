# IN PROGRESS, no shipped checkpoint yet (issue 28): PIP trained from scratch on sentences drawn from the
# instruction grammar (adapters/kuka/grammar.py) beside the two templates, read through MiniLM's
# contextual token states, centred and scaled as for the templates (docs/language.md). Four runs with a
# text reader in front of the cross-attention are rejected (benchmarks/NOTES.md, "Language that
# generalises"): the planner never read the reader's tokens. Without the reader, a 600-step single-mode
# run moved the right cube onto the right one in 60 % of first moves on the templates and as often on
# the dev paraphrases. This is that recipe on the full mix of tasks and modes; its first run had not
# grounded the sentences by step 4000, where it was stopped (NOTES).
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
  num_threads: 2
  eval_every: 1000
  eval_episodes: 24

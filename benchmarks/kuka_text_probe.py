"""Does a text encoder let the planner read the held-out paraphrases (the CI rows of Table 3)?

    python benchmarks/kuka_text_probe.py                                    # the bundled MiniLM
    python benchmarks/kuka_text_probe.py text_encoder.type=mpnet            # all-mpnet-base-v2
    python benchmarks/kuka_text_probe.py text_encoder.type=clip text_encoder.path=DIR

The planner trained on simple instructions sees 24 distinct sentences (12 ordered colour pairs x the
two templates). Whatever it learns to read in them must carry over to the 20 paraphrase templates. Three
probes of what the encoder offers, fitted (where they fit) on the 24 SI sentences, scored on the 240 CI ones:

- role: a logistic regression on each colour token's contextual state, "is this cube the top one?";
- nearest: the SI sentence nearest by the encoder's pooled sentence embedding, "same top and bottom?";
- template: the colours replaced by X and Y in the order named, which of the two templates (so written)
  is nearer: "is the bottom named first?" (no fitting at all; a retrieval front-end would need this).

50 % is chance for all three. Two more are fitted on 6000 sentences of the training grammar
(``adapters/kuka/grammar.py``) instead, and scored on the CI set and on the dev paraphrases:

- role, grammar: the same logistic regression on each colour token's state;
- reader, grammar: the planner's text reader (``model.text_reader_layers: 2``, width 128) over the frozen
  token states, trained for 1500 steps to say which colour token is the top cube.

The figures go to ``benchmarks/results/kuka-text-probe-<encoder>.json``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from adapters.kuka.episodes import COLOURS
from adapters.kuka.phrasings import COMPLEX_BELOW, COMPLEX_ON_TOP, simple_instruction
from compile_bench import RESULTS, invocation, machine
from film_pip.config import load_config
from film_pip.text_encoders import build_text_encoder

ROOT = Path(__file__).resolve().parent.parent

PAIRS = [(t, b) for t in COLOURS for b in COLOURS if t != b]
SI = [(simple_instruction(t, b, v), t, b) for t, b in PAIRS for v in range(2)]
CI_TEMPLATES = COMPLEX_ON_TOP + COMPLEX_BELOW
CI = [(tpl.format(top=t, bottom=b), t, b) for t, b in PAIRS for tpl in CI_TEMPLATES]


def _word(token: str) -> str:
    for mark in ("</w>", "Ġ", "▁", "##"):
        token = token.replace(mark, "")
    return token.lower()


@torch.no_grad()
def token_roles(encoder, items) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """(N, L, D) token states, (N, L) mask and (N, L) roles: 1 on the top cube's colour token, 0 on the
    bottom's, -1 elsewhere."""
    states, masks, roles = [], [], []
    for start in range(0, len(items), 256):
        chunk = items[start:start + 256]
        hidden, mask = encoder.embed_text([s for s, _, _ in chunk])
        role = torch.full(mask.shape, -1.0)
        for i, (sentence, top, _) in enumerate(chunk):
            ids = encoder.tokenizer([sentence])["input_ids"][0][: mask.shape[1]]
            for j, token in enumerate(encoder.tokenizer.convert_ids_to_tokens(ids)):
                if _word(token) in COLOURS:
                    role[i, j] = float(_word(token) == top)
        states += list(hidden.float())
        masks += list(mask)
        roles += list(role)
    length = max(m.shape[0] for m in masks)
    pad = lambda xs, fill: torch.stack([torch.cat([x, x.new_full((length - x.shape[0], *x.shape[1:]), fill)]) for x in xs])  # noqa: E731
    return pad(states, 0.0), pad(masks, False), pad(roles, -1.0)


def colour_states(encoder, items) -> tuple[torch.Tensor, torch.Tensor]:
    """Each colour token's contextual state, and 1 where that colour is the top cube."""
    states, _, roles = token_roles(encoder, items)
    keep = roles >= 0
    return states[keep], roles[keep]


def reader_probe(train: tuple, tests: list[tuple], steps: int = 1500, seed: int = 0) -> tuple[float, list[float]]:
    """The planner's text reader, fitted to say which colour token is the top cube: (fit, test accuracies)."""
    from film_pip.models.modeling_pip import InstructionReader

    torch.manual_seed(seed)
    x, m, y = train
    mean = x[m].mean(0)
    reader = InstructionReader(x.shape[-1], 128, 2, 4)
    head = torch.nn.Linear(128, 1)
    opt = torch.optim.AdamW([*reader.parameters(), *head.parameters()], lr=1e-3)
    logits = lambda xs, ms: head(reader(xs - mean, ms)).squeeze(-1)  # noqa: E731
    for _ in range(steps):
        idx = torch.randint(0, len(x), (64,))
        keep = y[idx] >= 0
        loss = torch.nn.functional.binary_cross_entropy_with_logits(logits(x[idx], m[idx])[keep], y[idx][keep])
        opt.zero_grad()
        loss.backward()
        opt.step()

    @torch.no_grad()
    def accuracy(xs, ms, ys) -> float:
        keep = ys >= 0
        return 100 * ((logits(xs, ms)[keep] > 0).float() == ys[keep]).float().mean().item()

    return accuracy(x[:1000], m[:1000], y[:1000]), [accuracy(*t) for t in tests]


def role_probe(train_x, train_y, test_x, steps: int = 2000) -> tuple[torch.Tensor, torch.Tensor]:
    """A logistic regression fitted on (train_x, train_y): its 0 / 1 predictions on train_x and test_x."""
    mean = train_x.mean(0)
    w = torch.zeros(train_x.shape[1], requires_grad=True)
    b = torch.zeros(1, requires_grad=True)
    opt = torch.optim.Adam([w, b], lr=0.01)
    for _ in range(steps):
        logits = (train_x - mean) @ w + b
        loss = torch.nn.functional.binary_cross_entropy_with_logits(logits, train_y) + 1e-3 * (w ** 2).sum()
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        return ((train_x - mean) @ w + b > 0).float(), ((test_x - mean) @ w + b > 0).float()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("overrides", nargs="*", help="dotted config overrides (text_encoder.*)")
    parser.add_argument("--config", default="configs/kuka-stack.yaml")
    args = parser.parse_args()
    torch.manual_seed(0)
    cfg = load_config(ROOT / args.config, args.overrides)
    encoder = build_text_encoder(cfg.text_encoder)

    train_x, train_y = colour_states(encoder, SI)
    test_x, test_y = colour_states(encoder, CI)
    if len(test_y) != 2 * len(CI) or len(train_y) != 2 * len(SI):
        raise SystemExit(f"the {encoder.name} tokenizer splits a colour word; the role probe needs one token each")
    fit, predicted = role_probe(train_x, train_y, test_x)
    right = predicted == test_y
    role_fit = (fit == train_y).float().mean().item()
    per_template = right.view(len(PAIRS), len(CI_TEMPLATES), 2).float().mean((0, 2))

    norm = torch.nn.functional.normalize
    with torch.no_grad():
        si_emb, ci_emb = encoder.embed_labels([s for s, _, _ in SI]), encoder.embed_labels([s for s, _, _ in CI])
    nearest = norm(ci_emb, dim=-1) @ norm(si_emb, dim=-1).T
    same = [SI[j][1:] == CI[i][1:] for i, j in enumerate(nearest.argmax(1).tolist())]

    import random

    from adapters.kuka.phrasings import DEV_BELOW, DEV_ON_TOP
    from adapters.kuka.grammar import grammar_instruction

    rng = random.Random(0)
    grammar = [(grammar_instruction(t, b, rng), t, b) for t, b in (rng.choice(PAIRS) for _ in range(6000))]
    dev = [(tpl.format(top=t, bottom=b), t, b) for t, b in PAIRS for tpl in DEV_ON_TOP + DEV_BELOW]
    g_roles, ci_roles, dev_roles = (token_roles(encoder, items) for items in (grammar, CI, dev))
    flat = lambda r: (r[0][r[2] >= 0], r[2][r[2] >= 0])  # noqa: E731
    g_fit, g_pred = role_probe(*flat(g_roles), torch.cat([flat(ci_roles)[0], flat(dev_roles)[0]]))
    ci_y, dev_y = flat(ci_roles)[1], flat(dev_roles)[1]
    g_ci = 100 * (g_pred[:len(ci_y)] == ci_y).float().mean().item()
    g_dev = 100 * (g_pred[len(ci_y):] == dev_y).float().mean().item()
    reader_fit, (reader_ci, reader_dev) = reader_probe(g_roles, [ci_roles, dev_roles])

    slots = [tpl.format(top="X", bottom="Y") for tpl in COMPLEX_ON_TOP]
    slots += [tpl.format(top="Y", bottom="X") for tpl in COMPLEX_BELOW]
    with torch.no_grad():
        templates = encoder.embed_labels([simple_instruction("X", "Y", 0), simple_instruction("Y", "X", 1)])
        slot_emb = encoder.embed_labels(slots)
    says_below = (norm(slot_emb, dim=-1) @ norm(templates, dim=-1).T).argmax(1)
    template_right = (says_below == torch.tensor([0] * len(COMPLEX_ON_TOP) + [1] * len(COMPLEX_BELOW)))

    result = {"command": invocation(), "machine": machine(), "encoder": encoder.name,
              "role_probe_si_fit": round(100 * role_fit, 1),
              "role_probe_ci": round(100 * right.float().mean().item(), 1),
              "role_probe_ci_on_top_templates": round(100 * per_template[:len(COMPLEX_ON_TOP)].mean().item(), 1),
              "role_probe_ci_below_templates": round(100 * per_template[len(COMPLEX_ON_TOP):].mean().item(), 1),
              "nearest_si_sentence_ci": round(100 * sum(same) / len(same), 1),
              "template_retrieval_ci": round(100 * template_right.float().mean().item(), 1),
              "grammar_sentences": len(grammar),
              "role_probe_grammar_fit": round(100 * (g_fit == flat(g_roles)[1]).float().mean().item(), 1),
              "role_probe_grammar_ci": round(g_ci, 1), "role_probe_grammar_dev": round(g_dev, 1),
              "reader_probe_grammar_fit": round(reader_fit, 1), "reader_probe_grammar_ci": round(reader_ci, 1),
              "reader_probe_grammar_dev": round(reader_dev, 1),
              "per_template": {tpl: round(100 * v, 1) for tpl, v in zip(CI_TEMPLATES, per_template.tolist())}}
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / f"kuka-text-probe-{encoder.name}.json").write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps({k: v for k, v in result.items() if k != "per_template"}, indent=1))


if __name__ == "__main__":
    main()

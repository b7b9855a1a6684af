import json

import pytest
import torch


def test_minilm_shapes_and_label_cache(minilm_encoder):
    e = minilm_encoder
    labels = e.embed_labels(["apple", "kiwi", "apple"])
    assert labels.shape == (3, 384)
    assert torch.allclose(labels[0], labels[2])
    assert torch.allclose(labels.norm(dim=-1), torch.ones(3), atol=1e-4)
    assert "kiwi" in e._label_cache
    tokens, mask = e.embed_text(["Go to the apple.", "Head for the big red apple now."])
    assert tokens.shape[0] == 2 and tokens.shape[2] == 384 and mask.shape == tokens.shape[:2]
    assert mask[1].sum() > mask[0].sum()


def test_minilm_is_semantic(minilm_encoder):
    a, b, c = minilm_encoder.embed_labels(["apple", "orange", "obstacle"])
    assert float(a @ b) > float(a @ c)


def test_onehot_unknown_name_embeds_to_oov_slot(onehot_encoder):
    e = onehot_encoder
    emb = e.embed_labels(["apple", "dragonfruit"])
    assert emb[0].argmax() != 0 and emb[1].argmax() == 0
    tokens, mask = e.embed_text(["Go to the apple.", "nothing known here"])
    assert tokens.shape[0] == 2 and mask[0].sum() == 1


def _write_tiny_clip(path):
    from transformers import CLIPTextConfig, CLIPTextModel

    words = ["go", "to", "the", "apple", "kiwi", "obstacle", "free", "agent", "unknown", "."]
    vocab = {"<|startoftext|>": 0, "<|endoftext|>": 1}
    for w in words:
        vocab[w + "</w>"] = len(vocab)
    for ch in "abcdefghijklmnopqrstuvwxyz.":
        vocab.setdefault(ch, len(vocab))
        vocab.setdefault(ch + "</w>", len(vocab))
    path.mkdir(parents=True, exist_ok=True)
    (path / "vocab.json").write_text(json.dumps(vocab))
    (path / "merges.txt").write_text("#version: 0.2\n")
    cfg = CLIPTextConfig(vocab_size=len(vocab), hidden_size=32, intermediate_size=64, num_hidden_layers=2,
                         num_attention_heads=2, max_position_embeddings=32, bos_token_id=0,
                         eos_token_id=1, pad_token_id=1)
    torch.manual_seed(0)
    CLIPTextModel(cfg).save_pretrained(path)
    from transformers import CLIPTokenizer

    CLIPTokenizer(str(path / "vocab.json"), str(path / "merges.txt")).save_pretrained(path)


def test_clip_loads_a_tiny_local_model(tmp_path):
    from film_pip.text_encoders import build_text_encoder

    _write_tiny_clip(tmp_path / "clip")
    enc = build_text_encoder({"type": "clip", "path": str(tmp_path / "clip")})
    assert enc.label_dim == 32
    labels = enc.embed_labels(["apple", "kiwi"])
    assert labels.shape == (2, 32) and not torch.allclose(labels[0], labels[1])
    tokens, mask = enc.embed_text(["go to the apple ."])
    assert tokens.shape[-1] == 32 and mask.all()


def test_clip_missing_directory_is_a_clear_error(tmp_path):
    from film_pip.text_encoders import build_text_encoder

    with pytest.raises(OSError, match="text_encoder.path"):
        build_text_encoder({"type": "clip", "path": str(tmp_path / "nowhere")})

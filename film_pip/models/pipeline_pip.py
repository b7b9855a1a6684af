"""PIPPipeline: canvas + instruction -> painted plan, with the denoising loop written out.

Like a diffusers pipeline it holds its components apart (UNet, scheduler, text encoder, the
frozen label-embedding table) and saves them diffusers-natively::

    checkpoint/
      unet/                      UNet2DConditionModel.save_pretrained (safetensors)
      scheduler/                 scheduler_config.json
      map_encoder/               only for the 'PIP - o' ablation
      canvas_projection/         only where model.canvas_channels projects the label table
      instruction_reader/        only where model.text_reader_layers reads the tokens first
      phrasing_reader/           only where model.phrasing_reader_layers rewrites any phrasing first
      planner_config.json        text encoder, canvas vocabulary, world, model section
      token_whitening.safetensors  only where model.token_whiten whitens the tokens

The label table is not saved: it is rebuilt from the text encoder and the vocabulary, so an
object name the model never saw is embedded on the fly rather than rejected.
"""

from __future__ import annotations

import copy
import inspect
import json
import re
from pathlib import Path
from typing import Any

import torch
from safetensors.torch import load_file, save_file
from diffusers import (DDIMScheduler, DPMSolverMultistepScheduler, UNet2DConditionModel,
                       UniPCMultistepScheduler)

from film_pip.config import PIPModelSection
from film_pip.models.modeling_phrasing import PhrasingReader
from film_pip.models.modeling_pip import (CanvasProjection, InstructionReader, MapVectorEncoder, build_unet,
                                          canvas_channels, plan_channels, reader_token_dim)
from film_pip.text_encoders import TextEncoder, build_text_encoder
from film_pip.types import SPECIAL_LABELS

SCHEDULERS = {"ddim": DDIMScheduler, "dpm": DPMSolverMultistepScheduler, "unipc": UniPCMultistepScheduler}
PLANNER_CONFIG = "planner_config.json"
OPTIONAL_COMPONENTS = {"map_encoder": MapVectorEncoder, "canvas_projection": CanvasProjection,
                       "instruction_reader": InstructionReader, "phrasing_reader": PhrasingReader}


UNCONDITIONAL = ""  # the instruction of classifier-free guidance's unconditional plan
SENTENCE_END = re.compile(r"(?<=[.!?])\s+")
TOKEN_WHITENING = "token_whitening.safetensors"


def split_sentences(text: str) -> list[str]:
    """``model.sentence_tokens``: the sentences of an instruction, split after . ! or ? and a space."""
    return [s for s in SENTENCE_END.split(text.strip()) if s] or [text]


def whitening_matrix(centred: torch.Tensor, ridge: float) -> torch.Tensor:
    """(D, D) ZCA whitening of (N, D) centred tokens, with ``ridge`` x the largest variance added to every
    variance, rescaled so that the whitened tokens keep the centred tokens' RMS."""
    centred = centred.double()
    lam, vectors = torch.linalg.eigh(centred.T @ centred / centred.shape[0])
    lam = lam.clamp(min=0.0)
    w = vectors @ torch.diag((lam + ridge * lam.max()).rsqrt()) @ vectors.T
    scale = (centred.pow(2).sum(-1).mean() / (centred @ w).pow(2).sum(-1).mean()).sqrt()
    return (w * scale).float()


def make_scheduler(model_cfg: PIPModelSection) -> DDIMScheduler:
    return DDIMScheduler(
        num_train_timesteps=model_cfg.num_train_timesteps,
        beta_schedule=model_cfg.beta_schedule,
        prediction_type=model_cfg.prediction_type,
        clip_sample=True,
        clip_sample_range=1.0,
        set_alpha_to_one=True,
        timestep_spacing="trailing",  # the first step starts from pure noise at any step count
    )


class PIPPipeline:
    def __init__(self, unet: UNet2DConditionModel, scheduler: DDIMScheduler, text_encoder: TextEncoder,
                 vocabulary: list[str], model_cfg: PIPModelSection, meta: dict[str, Any] | None = None,
                 map_encoder: MapVectorEncoder | None = None, canvas_scale: float | None = None,
                 canvas_projection: CanvasProjection | None = None, token_mean: list[float] | None = None,
                 label_mean: list[float] | None = None, instruction_reader: InstructionReader | None = None,
                 phrasing_reader: PhrasingReader | None = None, token_whitening: torch.Tensor | None = None):
        self.unet = unet
        self.instruction_reader = instruction_reader
        self.phrasing_reader = phrasing_reader
        self.token_mean = None if token_mean is None else torch.tensor(token_mean, dtype=torch.float32)
        self.token_whitening = None if token_whitening is None else token_whitening.float()
        self.canvas_projection = canvas_projection
        self.scheduler = scheduler
        self.text_encoder = text_encoder
        self.model_cfg = model_cfg
        self.map_encoder = map_encoder
        self.meta = dict(meta or {})
        self.vocabulary: list[str] = list(vocabulary)
        self._index = {n: i for i, n in enumerate(self.vocabulary)}
        self.label_table = text_encoder.embed_labels(self.vocabulary)
        self.label_mean = None
        if model_cfg.label_center:  # fixed from the training vocabulary; names added later are shifted alike
            self.label_mean = (self.label_table.mean(0) if label_mean is None
                               else torch.tensor(label_mean, dtype=self.label_table.dtype))
        if canvas_scale is None:
            centred = self.label_table - (0.0 if self.label_mean is None else self.label_mean)
            canvas_scale = model_cfg.canvas_scale or 1.0 / float(centred.pow(2).mean().sqrt())
        self.canvas_scale = float(canvas_scale)
        self._instructions: dict[str, torch.Tensor] = {}
        self._pieces: dict[str, torch.Tensor] = {}  # what the text encoder was run on: texts or sentences
        self._rewritten: dict[str, str] = {}  # the phrasing reader's canonical sentence per sentence
        self.plan_channels = plan_channels(model_cfg)

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def create(cls, model_cfg: PIPModelSection, text_encoder: TextEncoder, vocabulary: list[str],
               size: tuple[int, int], meta: dict | None = None) -> "PIPPipeline":
        vocab = list(dict.fromkeys(list(SPECIAL_LABELS) + list(vocabulary)))
        unet = build_unet(model_cfg, text_encoder.label_dim, text_encoder.token_dim, size[0])
        channels = canvas_channels(model_cfg, text_encoder.label_dim)
        projection = None
        if model_cfg.canvas_channels:
            projection = CanvasProjection(text_encoder.label_dim, channels)
        map_encoder = None
        token_dim = reader_token_dim(model_cfg, text_encoder.token_dim)
        if model_cfg.map_input == "vector":
            map_encoder = MapVectorEncoder(channels, size[0], size[1], model_cfg.cross_attention_dim or token_dim)
        reader = None
        if model_cfg.text_reader_layers:
            reader = InstructionReader(text_encoder.token_dim, model_cfg.text_reader_width,
                                       model_cfg.text_reader_layers, model_cfg.text_reader_heads)
        phrasing = None
        if model_cfg.phrasing_reader_layers:
            phrasing = PhrasingReader(text_encoder.token_dim, model_cfg.phrasing_reader_width,
                                      model_cfg.phrasing_reader_layers, model_cfg.phrasing_reader_heads)
        meta = {"size": list(size), **(meta or {})}
        return cls(unet, make_scheduler(model_cfg), text_encoder, vocab, model_cfg, meta, map_encoder,
                   canvas_projection=projection, instruction_reader=reader, phrasing_reader=phrasing)

    @property
    def device(self) -> torch.device:
        return self.unet.device

    def to(self, device: str | torch.device) -> "PIPPipeline":
        for module in self.trainable_modules():
            module.to(device)
        return self

    def components(self) -> dict[str, torch.nn.Module]:
        """The trained networks by folder name: the UNet and whichever optional ones exist."""
        found = {name: getattr(self, name) for name in OPTIONAL_COMPONENTS if getattr(self, name) is not None}
        return {"unet": self.unet, **found}

    def trainable_modules(self) -> list[torch.nn.Module]:
        return list(self.components().values())

    # -- conditioning ------------------------------------------------------------------------
    def label_ids(self, names: list[str]) -> torch.Tensor:
        """Ids into this pipeline's vocabulary; names it has never seen are embedded and added."""
        new = [n for n in dict.fromkeys(names) if n not in self._index]
        if new:
            self.label_table = torch.cat([self.label_table, self.text_encoder.embed_labels(new)])
            for n in new:
                self._index[n] = len(self.vocabulary)
                self.vocabulary.append(n)
        return torch.tensor([self._index[n] for n in names], dtype=torch.long)

    def encode_canvas(self, label_ids: torch.Tensor) -> torch.Tensor:
        """(B, H, W) vocabulary ids -> (B, C, H, W) canvas, gathered at the point of use."""
        table = self.label_table.to(label_ids.device)
        if self.label_mean is not None:
            table = table - self.label_mean.to(table.device)
        table = table * self.canvas_scale
        if self.canvas_projection is not None:
            table = self.canvas_projection(table.to(self.canvas_projection.dtype))
        return table[label_ids].permute(0, 3, 1, 2).contiguous()

    def embed_instructions(self, texts: list[str]) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, L, D) the text encoder's token states of the texts as written, and (B, L) mask; each distinct
        text (with ``model.sentence_tokens``, each distinct sentence) is encoded once."""
        split = self.model_cfg.sentence_tokens
        pieces = {t: split_sentences(t) if split else [t] for t in dict.fromkeys(texts) if t not in self._instructions}
        missing = [p for p in dict.fromkeys(p for ps in pieces.values() for p in ps) if p not in self._pieces]
        for start in range(0, len(missing), 256):
            chunk = missing[start: start + 256]
            emb, mask = self.text_encoder.embed_text(chunk)
            for t, e, m in zip(chunk, emb, mask):
                self._pieces[t] = e[m].to(torch.float16)
        for t, ps in pieces.items():
            self._instructions[t] = self._pieces[ps[0]] if len(ps) == 1 else torch.cat([self._pieces[p] for p in ps])
        return self._padded([self._instructions[t] for t in texts])

    def _padded(self, states: list[torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
        length = max(e.shape[0] for e in states)
        out = torch.zeros(len(states), length, self.text_encoder.token_dim)
        mask = torch.zeros(len(states), length, dtype=torch.bool)
        for i, e in enumerate(states):
            out[i, : e.shape[0]] = e.float()
            mask[i, : e.shape[0]] = True
        return out, mask

    @torch.no_grad()
    def read_phrasings(self, texts: list[str]) -> list[str]:
        """The canonical phrasing the phrasing reader writes for each text: each sentence (one constraint)
        is read alone and the written sentences are joined; cached per distinct sentence. The empty
        instruction (classifier-free guidance's unconditional one) stays empty."""
        missing = [s for s in dict.fromkeys(s for t in texts if t.strip() for s in split_sentences(t))
                   if s not in self._rewritten]
        reader = self.phrasing_reader
        for start in range(0, len(missing), 256):
            chunk = missing[start: start + 256]
            tokens, mask = self.embed_instructions(chunk)
            for s, w in zip(chunk, reader.write(tokens.to(reader.device, reader.dtype), mask.to(reader.device))):
                self._rewritten[s] = self.text_encoder.text_of(w)
        return [" ".join(self._rewritten[s] for s in split_sentences(t)) if t.strip() else t for t in texts]

    def forget_rewrites(self) -> None:
        """Drop the cached rewrites (after the phrasing reader's weights change)."""
        self._rewritten.clear()

    def encode_instructions(self, texts: list[str]) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, L, D) the token states the planner reads and (B, L) mask: the encoder's states of the texts, or
        with a phrasing reader, of the canonical phrasing it writes for them."""
        if self.phrasing_reader is None:
            return self.embed_instructions(texts)
        return self.embed_instructions(self.read_phrasings(texts))

    def fit_token_mean(self, instructions: list[str]) -> None:
        """``model.token_center``: the mean token over the distinct training instructions, and with
        ``model.token_whiten`` the whitening of the centred tokens."""
        tokens = self._distinct_tokens(instructions)
        self.token_mean = tokens.mean(0)
        if self.model_cfg.token_whiten is not None:
            self.token_whitening = whitening_matrix(tokens - self.token_mean, self.model_cfg.token_whiten)

    def fit_token_whitening(self, instructions: list[str]) -> None:
        """``model.token_whiten``: the whitening of the distinct training instructions' tokens, centred on
        the token mean the pipeline holds (a mean kept from ``train.init_from`` stays as it is)."""
        if self.token_mean is None:
            raise ValueError("model.token_whiten: no token mean yet; call fit_token_mean(training instructions)")
        centred = self._distinct_tokens(instructions) - self.token_mean
        self.token_whitening = whitening_matrix(centred, self.model_cfg.token_whiten)

    def _distinct_tokens(self, instructions: list[str]) -> torch.Tensor:
        distinct = list(dict.fromkeys(instructions))
        self.embed_instructions(distinct)  # fills the per-text cache of unpadded tokens
        return torch.cat([self._instructions[t] for t in distinct]).float()

    def read_instructions(self, tokens: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """What the UNet reads of the encoder's tokens: centred, whitened, scaled and (with a text reader) read."""
        if self.model_cfg.token_center:
            if self.token_mean is None:
                raise ValueError("model.token_center: no token mean yet; call fit_token_mean(training instructions)")
            tokens = (tokens - self.token_mean.to(tokens.device, tokens.dtype)) * mask.unsqueeze(-1)
        if self.model_cfg.token_whiten is not None:
            if self.token_whitening is None:
                raise ValueError("model.token_whiten: no whitening yet; call fit_token_mean (or, around a kept "
                                 "centring, fit_token_whitening) with the training instructions")
            tokens = tokens @ self.token_whitening.to(tokens.device, tokens.dtype)
        if self.instruction_reader is not None:
            # the reader's output is layer-normed to unit RMS, and at unit RMS the plans ignored it (the
            # same as the raw tokens before token_scale): the scale goes on what the UNet reads
            tokens = self.instruction_reader(tokens.to(self.instruction_reader.dtype), mask)
        return tokens * self.model_cfg.token_scale

    def condition(self, canvas: torch.Tensor, tokens: torch.Tensor,
                  mask: torch.Tensor) -> tuple[torch.Tensor | None, dict[str, torch.Tensor]]:
        """(spatial conditioning or None, the UNet's conditioning arguments): the tokens (plus the
        map token in the 'PIP - o' ablation) and, with ``model.text_film``, the instruction's mean
        token as the class embedding."""
        tokens = self.read_instructions(tokens, mask)
        kwargs = {"encoder_hidden_states": tokens, "encoder_attention_mask": mask}
        if self.model_cfg.text_film:
            m = mask.to(tokens.dtype).unsqueeze(-1)
            kwargs["class_labels"] = (tokens * m).sum(1) / m.sum(1).clamp(min=1.0)
        if self.map_encoder is None:
            return canvas, kwargs
        map_token = self.map_encoder(canvas)
        if map_token.shape[-1] != tokens.shape[-1]:
            raise ValueError("map_encoder width must match the token width")
        ones = torch.ones(mask.shape[0], 1, dtype=torch.bool, device=mask.device)
        kwargs.update(encoder_hidden_states=torch.cat([tokens, map_token], 1),
                      encoder_attention_mask=torch.cat([mask, ones], 1))
        return None, kwargs

    @property
    def regression_timestep(self) -> int:
        """``model.objective: regression`` runs the UNet once, at the noisiest timestep, on zeros."""
        return self.scheduler.config.num_train_timesteps - 1

    def denoise_step_input(self, spatial: torch.Tensor | None, x: torch.Tensor) -> torch.Tensor:
        return x if spatial is None else torch.cat([spatial, x], 1)

    # -- sampling ----------------------------------------------------------------------------
    @torch.no_grad()
    def __call__(self, label_ids: torch.Tensor, instructions: list[str], num_inference_steps: int = 5,
                 generator: torch.Generator | None = None, init: torch.Tensor | None = None,
                 strength: float = 1.0, scheduler: str = "ddim", guidance_scale: float = 1.0,
                 known: torch.Tensor | None = None, known_mask: torch.Tensor | None = None) -> tuple[torch.Tensor, int]:
        """Paints plans for a batch. Returns ((B, P, H, W) plans in [-1, 1], denoiser calls).

        ``init`` (B, P, H, W) warm-starts from earlier plans: they are noised to ``strength``
        of the way to pure noise and denoised from there, so fewer steps run. ``guidance_scale`` above
        1 is classifier-free guidance: each step also denoises with the empty instruction (in the same
        batch) and moves the prediction that much further from it (for checkpoints trained with
        ``train.instruction_dropout``). ``known`` (B, P, H, W) in [-1, 1], where ``known_mask`` (broadcast
        to it) is set, is inpainted around: before each step those entries are replaced by ``known``
        noised to that step's level, and the plan returns them as given.
        """
        sched = self.scheduler if scheduler == "ddim" else SCHEDULERS[scheduler].from_config(self.scheduler.config)
        device = self.device
        dtype = self.unet.dtype
        label_ids = label_ids.to(device)
        canvas = self.encode_canvas(label_ids).to(dtype)
        b, _, h, w = canvas.shape
        guided = guidance_scale != 1.0 and self.model_cfg.objective != "regression"
        if guided:
            instructions, canvas = list(instructions) + [UNCONDITIONAL] * b, torch.cat([canvas, canvas])
        tokens, mask = self.encode_instructions(instructions)
        spatial, cond = self.condition(canvas, tokens.to(device, dtype), mask.to(device))
        if known is not None:
            known_mask = torch.ones_like(known, dtype=torch.bool) if known_mask is None else known_mask
            known, known_mask = known.to(device, dtype), known_mask.to(device)
        if self.model_cfg.objective == "regression":  # BC: one pass, no noise, nothing to warm-start
            t = torch.tensor(self.regression_timestep, device=device)
            x = torch.zeros((b, self.plan_channels, h, w), device=device, dtype=dtype)
            out = self.unet(self.denoise_step_input(spatial, x), t, **cond).sample
            if known is not None:
                out = torch.where(known_mask, known, out)
            return out.clamp(-1, 1).float(), 1
        sched.set_timesteps(num_inference_steps, device=device)
        timesteps = sched.timesteps
        shape = (b, self.plan_channels, h, w)
        noise = torch.randn(shape, generator=generator, device="cpu").to(device, dtype)
        if init is not None and strength < 1.0:
            keep = max(1, min(num_inference_steps, int(round(num_inference_steps * strength))))
            timesteps = timesteps[num_inference_steps - keep:]
            if hasattr(sched, "set_begin_index"):
                sched.set_begin_index(num_inference_steps - keep)
            x = sched.add_noise(init.to(device, dtype), noise, timesteps[:1].repeat(b))
        else:
            x = noise * sched.init_noise_sigma
        # as diffusers pipelines do: pass a generator only to solvers whose step() takes one
        extra = {"generator": generator} if "generator" in inspect.signature(sched.step).parameters else {}
        for t in timesteps:
            if known is not None:
                x = torch.where(known_mask, sched.add_noise(known, noise, t.reshape(1).repeat(b)), x)
            xin = sched.scale_model_input(x, t)
            inp = self.denoise_step_input(spatial, torch.cat([xin, xin]) if guided else xin)
            out = self.unet(inp, t, **cond).sample
            if guided:
                conditional, unconditional = out.chunk(2)
                out = unconditional + guidance_scale * (conditional - unconditional)
            x = sched.step(out, t, x, **extra).prev_sample
        if known is not None:
            x = torch.where(known_mask, known, x)
        return x.clamp(-1, 1).float(), len(timesteps)

    # -- persistence -------------------------------------------------------------------------
    def save_pretrained(self, path: str | Path, fp16: bool = False) -> None:
        path = Path(path)
        path.mkdir(parents=True, exist_ok=True)
        for name, module in self.components().items():
            if fp16:  # shipped checkpoints: half the bytes; loading casts back to float32
                module = copy.deepcopy(module).half()
            module.save_pretrained(path / name, safe_serialization=True)
        self.scheduler.save_pretrained(path / "scheduler")
        info = {
            "format": 1,
            "text_encoder": self.text_encoder.spec(),
            "vocabulary": self.vocabulary,
            "canvas_scale": self.canvas_scale,
            "token_mean": None if self.token_mean is None else self.token_mean.tolist(),
            "label_mean": None if self.label_mean is None else self.label_mean.tolist(),
            "model": self.model_cfg.model_dump(mode="json"),
            **self.meta,
        }
        (path / PLANNER_CONFIG).write_text(json.dumps(info, indent=2))
        if self.token_whitening is not None:  # (D, D): too big for the JSON file
            w = self.token_whitening.half() if fp16 else self.token_whitening
            save_file({"token_whitening": w.contiguous()}, str(path / TOKEN_WHITENING))
        else:  # a folder saved over must not keep another model's whitening
            (path / TOKEN_WHITENING).unlink(missing_ok=True)

    @classmethod
    def from_pretrained(cls, path: str | Path, text_encoder: TextEncoder | None = None,
                        device: str = "cpu") -> "PIPPipeline":
        path = Path(path)
        cfg_file = path / PLANNER_CONFIG
        if not cfg_file.is_file():
            raise FileNotFoundError(f"{path}: not a PIP checkpoint (no {PLANNER_CONFIG})")
        info = json.loads(cfg_file.read_text())
        model_cfg = PIPModelSection.model_validate(info.pop("model"))
        encoder = text_encoder or build_text_encoder(info["text_encoder"])
        unet = UNet2DConditionModel.from_pretrained(path / "unet", torch_dtype=torch.float32)
        optional = {name: kind.from_pretrained(path / name, torch_dtype=torch.float32).eval()
                    for name, kind in OPTIONAL_COMPONENTS.items() if (path / name).is_dir()}
        scheduler = DDIMScheduler.from_pretrained(path / "scheduler")
        vocab = info.pop("vocabulary")
        scale = info.pop("canvas_scale")
        token_mean = info.pop("token_mean", None)
        label_mean = info.pop("label_mean", None)
        info.pop("text_encoder")
        info.pop("format", None)
        whitening = (load_file(str(path / TOKEN_WHITENING))["token_whitening"]
                     if (path / TOKEN_WHITENING).is_file() else None)
        pipe = cls(unet.eval(), scheduler, encoder, vocab, model_cfg, info, canvas_scale=scale,
                   token_mean=token_mean, label_mean=label_mean, token_whitening=whitening, **optional)
        return pipe.to(device)


def num_parameters(pipe: PIPPipeline) -> int:
    return sum(p.numel() for m in pipe.trainable_modules() for p in m.parameters())

"""The ``learned`` detector: a small fully convolutional segmentation network (RGB -> a class per
pixel), whose connected regions of each object class become the detections.

It is trained on recorded replica frames (``adapters/replica/detector_training.py``, reproduced by
``film-pip train configs/detector-learned.yaml``) and ships as ``builtin:replica-seg``: a
``config.json`` (classes, widths) and fp16 ``model.safetensors``, no pickles.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Literal

import numpy as np
import torch
from pydantic import BaseModel, ConfigDict, Field
from scipy import ndimage
from torch import nn

from perception.base import Detections, Detector, check_rgb

BUILTIN = Path(__file__).resolve().parent / "checkpoints"
STUFF = ("background", "floor", "wall", "furniture")


def _block(cin: int, cout: int, stride: int = 1, dilation: int = 1) -> nn.Sequential:
    # GroupNorm, not BatchNorm: running statistics gathered on small training crops wrecked eval mode
    # (measured: 95 % pixel accuracy in train mode, 38 % in eval mode on held-out frames)
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, padding=dilation, dilation=dilation),
                         nn.GroupNorm(8, cout), nn.ReLU(inplace=True))


class SegNet(nn.Module):
    """Two strided stages, a dilated context block, two skip-connected upsampling stages, and a
    per-pixel colour branch beside them."""

    def __init__(self, num_classes: int, width: int = 32):
        super().__init__()
        w = width
        # 1 x 1 convolutions on each pixel's colour: the replica's classes differ by chromaticity
        # (0.07 apart at the closest), a lookup the 3 x 3 stages alone learned slowly
        self.colour = nn.Sequential(nn.Conv2d(6, 2 * w, 1), nn.ReLU(inplace=True), nn.Conv2d(2 * w, 2 * w, 1),
                                    nn.ReLU(inplace=True))
        self.stem = _block(6, w)
        self.down1 = _block(w, w, stride=2)
        self.down2 = _block(w, 2 * w, stride=2)
        self.context = nn.Sequential(_block(2 * w, 2 * w, dilation=2), _block(2 * w, 2 * w, dilation=4))
        self.up1 = _block(3 * w, w)
        self.up2 = _block(2 * w, w)
        self.head = nn.Conv2d(3 * w, num_classes, 1)

    def forward(self, rgb: torch.Tensor) -> torch.Tensor:
        """(B, 3, H, W) floats in [0, 1] -> (B, classes, H, W) logits."""
        # chromaticity beside the colour: a face's shading scales its RGB but keeps its ratios, and the
        # replica tells classes apart by colour
        chroma = rgb / rgb.sum(1, keepdim=True).clamp_min(1e-3)
        pixel = torch.cat([rgb, 3.0 * chroma], 1)  # x3: chromaticity is 1/3 on grey
        s0 = self.stem(pixel)
        s1 = self.down1(s0)
        x = self.context(self.down2(s1))
        x = nn.functional.interpolate(x, size=s1.shape[-2:], mode="bilinear", align_corners=False)
        x = self.up1(torch.cat([x, s1], 1))
        x = nn.functional.interpolate(x, size=s0.shape[-2:], mode="bilinear", align_corners=False)
        return self.head(torch.cat([self.up2(torch.cat([x, s0], 1)), self.colour(pixel)], 1))


def save_segnet(model: SegNet, classes: list[str], width: int, folder: str | Path,
                training: dict | None = None) -> Path:
    """``config.json`` (classes, width, and what ``training`` says: steps, frames, wall time) and fp16
    ``model.safetensors``."""
    from safetensors.torch import save_file

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    meta = {"classes": classes, "width": width, **({"training": training} if training else {})}
    (folder / "config.json").write_text(json.dumps(meta, indent=1))
    save_file({k: v.detach().half().contiguous() for k, v in model.state_dict().items()}, folder / "model.safetensors")
    return folder


def load_segnet(path: str | Path) -> tuple[SegNet, list[str]]:
    from safetensors.torch import load_file

    folder = BUILTIN / str(path).split(":", 1)[1] if str(path).startswith("builtin:") else Path(path)
    if not (folder / "config.json").is_file():
        raise FileNotFoundError(f"learned detector checkpoint {path!r}: no config.json in {folder} "
                                "(train one with: film-pip train configs/detector-learned.yaml)")
    meta = json.loads((folder / "config.json").read_text())
    model = SegNet(len(meta["classes"]), int(meta["width"]))
    model.load_state_dict({k: v.float() for k, v in load_file(folder / "model.safetensors").items()})
    return model.eval(), list(meta["classes"])


class LearnedDetectorConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")
    type: Literal["learned"] = "learned"
    checkpoint: str = Field("builtin:replica-seg", description="a folder with config.json + model.safetensors")
    min_pixels: int = Field(12, ge=1, description="smaller regions are dropped (speckle)")
    min_score: float = Field(0.5, ge=0, le=1, description="regions of lower mean class probability are dropped")


class LearnedDetector(Detector):
    config_class = LearnedDetectorConfig

    def __init__(self, model: SegNet, classes: list[str], config: LearnedDetectorConfig | None = None):
        self.model, self.classes = model, classes
        self.config = config or LearnedDetectorConfig()

    @classmethod
    def from_config(cls, config: LearnedDetectorConfig) -> "LearnedDetector":
        model, classes = load_segnet(config.checkpoint)
        return cls(model, classes, config)

    @torch.no_grad()
    def class_map(self, rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(H, W) class ids and their probabilities."""
        x = torch.from_numpy(np.ascontiguousarray(rgb)).permute(2, 0, 1)[None].float() / 255.0
        prob = self.model(x).softmax(1)[0]
        score, ids = prob.max(0)
        return ids.numpy(), score.numpy()

    def __call__(self, rgb: np.ndarray, **_) -> Detections:
        check_rgb(rgb)
        ids, score = self.class_map(rgb)
        masks, labels, scores = [], [], []
        for k in np.unique(ids):
            name = self.classes[int(k)]
            if name in STUFF:
                continue
            regions, n = ndimage.label(ids == k)
            for r in range(1, n + 1):
                mask = regions == r
                s = float(score[mask].mean())
                if mask.sum() >= self.config.min_pixels and s >= self.config.min_score:
                    masks.append(mask)
                    labels.append(name)
                    scores.append(s)
        h, w = ids.shape
        stack = np.stack(masks) if masks else np.zeros((0, h, w), bool)
        return Detections(stack, labels, np.asarray(scores, np.float32))

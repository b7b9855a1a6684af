"""Builds PIP's denoiser: a diffusers ``UNet2DConditionModel`` over the map canvas.

The canvas (H x W x C label embeddings) is the known part of the image. It is concatenated to the
noisy plan as input channels and never denoised: the UNet sees C + 2 channels and predicts the 2
plan channels (path, goal), so nothing can overwrite the map. The instruction's token embeddings
condition every CrossAttn block and, with ``model.text_film``, their mean also scales and shifts
every ResNet block (added to the timestep embedding).
"""

from __future__ import annotations

import torch
from diffusers import ModelMixin, UNet2DConditionModel
from diffusers.configuration_utils import ConfigMixin, register_to_config

from film_pip.config import PIPModelSection


def plan_channels(model_cfg: PIPModelSection) -> int:
    return 2 if model_cfg.goal_channel else 1


def canvas_channels(model_cfg: PIPModelSection, label_dim: int) -> int:
    """Channels per canvas cell the denoiser sees: the label width, or its learned projection."""
    return model_cfg.canvas_channels or label_dim


def reader_token_dim(model_cfg: PIPModelSection, token_dim: int) -> int:
    """The width of the tokens the UNet reads: the encoder's, or the text reader's."""
    return model_cfg.text_reader_width if model_cfg.text_reader_layers else token_dim


def build_unet(model_cfg: PIPModelSection, label_dim: int, token_dim: int,
               sample_size: int) -> UNet2DConditionModel:
    """C canvas channels + the plan channels in, the plan channels out."""
    token_dim = reader_token_dim(model_cfg, token_dim)
    out_ch = plan_channels(model_cfg)
    in_ch = out_ch + (canvas_channels(model_cfg, label_dim) if model_cfg.map_input == "canvas" else 0)
    cross_dim = model_cfg.cross_attention_dim or token_dim
    kwargs = {}
    if cross_dim != token_dim:  # the paper maps L x 512 CLIP tokens to L x 1024
        kwargs = {"encoder_hid_dim": token_dim, "encoder_hid_dim_type": "text_proj"}
    if model_cfg.text_film:
        # Cross-attention over one or two tokens adds the same vector at every cell; which cube is
        # picked and which receives it needs (cell label) x (instruction) products, which a scale does.
        kwargs.update(class_embed_type="projection", projection_class_embeddings_input_dim=token_dim,
                      resnet_time_scale_shift="scale_shift")
    return UNet2DConditionModel(
        sample_size=sample_size,
        in_channels=in_ch,
        out_channels=out_ch,
        block_out_channels=tuple(model_cfg.block_out_channels),
        down_block_types=tuple(model_cfg.down_block_types),
        up_block_types=tuple(model_cfg.up_block_types),
        layers_per_block=model_cfg.layers_per_block,
        attention_head_dim=model_cfg.attention_head_dim,
        norm_num_groups=model_cfg.norm_num_groups,
        cross_attention_dim=cross_dim,
        **kwargs,
    )


class MapVectorEncoder(ModelMixin, ConfigMixin):
    """The 'PIP - o' ablation: the whole map condensed into one vector, given as one extra token.

    Each cell's label embedding is squeezed to ``cell_dim`` numbers, the grid is flattened and a
    linear layer turns it into a token of the UNet's cross-attention width.
    """

    @register_to_config
    def __init__(self, label_dim: int, height: int, width: int, token_dim: int, cell_dim: int = 8):
        super().__init__()
        self.cell = torch.nn.Linear(label_dim, cell_dim)
        self.proj = torch.nn.Linear(height * width * cell_dim, token_dim)

    def forward(self, canvas: torch.Tensor) -> torch.Tensor:
        """(B, C, H, W) canvas -> (B, 1, token_dim)."""
        cells = self.cell(canvas.permute(0, 2, 3, 1))
        return self.proj(torch.nn.functional.silu(cells).flatten(1)).unsqueeze(1)


class CanvasProjection(ModelMixin, ConfigMixin):
    """A learned linear map of the label table to fewer channels, applied before the gather.

    The denoiser's first convolution is linear in its input, so projecting 384-wide label
    embeddings to a few dozen channels costs little capacity, while the gathered canvas and that
    convolution shrink by the same factor (most of a CPU training step at 48 x 48). Unseen names
    still work: their text embedding is projected like any other.
    """

    @register_to_config
    def __init__(self, label_dim: int, channels: int):
        super().__init__()
        self.proj = torch.nn.Linear(label_dim, channels, bias=False)
        torch.nn.init.normal_(self.proj.weight, std=label_dim ** -0.5)

    def forward(self, table: torch.Tensor) -> torch.Tensor:
        """(V, label_dim) label table -> (V, channels)."""
        return self.proj(table)


class InstructionReader(ModelMixin, ConfigMixin):
    """``model.text_reader_layers``: a few transformer layers over the frozen encoder's token states.

    The encoder's contextual states hold the words and their order, but which cube a sentence puts on
    top is a relation between tokens ("put red under blue", "blue is supported by red"); trained with
    the planner on varied phrasings, these layers compute it, and the cross-attention reads their output.
    """

    @register_to_config
    def __init__(self, token_dim: int, width: int = 128, layers: int = 2, heads: int = 4):
        super().__init__()
        self.inp = torch.nn.Linear(token_dim, width)
        layer = torch.nn.TransformerEncoderLayer(width, heads, 2 * width, dropout=0.0, batch_first=True,
                                                 norm_first=True)
        self.blocks = torch.nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)
        self.norm = torch.nn.LayerNorm(width)

    def forward(self, tokens: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """(B, L, token_dim) token states and (B, L) mask -> (B, L, width), zero where masked."""
        x = self.blocks(self.inp(tokens), src_key_padding_mask=~mask)
        return self.norm(x) * mask.unsqueeze(-1).to(x.dtype)

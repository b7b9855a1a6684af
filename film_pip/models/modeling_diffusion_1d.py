"""Table 2's DP and DD as the paper built them: the grid flattened into a 1-D vector, a diffusers
``UNet1DModel`` over the plan's time axis (film_pip/planners/diffusion_1d.py plans with them).

- ``GridVector``: the grid observation (film_pip/planners/grid_encoder.py: label ids, target, reference,
  direction) embedded cell by cell, flattened into one vector and projected to ``condition_channels``;
  the UNet reads it as extra input channels, the same at every time step.
- DP (diffusion policy) denoises the next ``horizon`` moves, one-hot over the four moves and "stop".
- DD (decision diffuser) denoises the agent's next ``horizon`` cells (row, col scaled to [-1, 1]), the
  first one inpainted as the agent's cell at every denoising step, as Diffuser conditions on the
  current state; ``InverseDynamics`` reads the move between two consecutive cells.
The schedule is PIP's family: DDIM, squared-cosine betas, 100 training steps, the sample predicted.
"""

from __future__ import annotations

import torch
from diffusers import ConfigMixin, DDIMScheduler, ModelMixin, UNet1DModel
from diffusers.configuration_utils import register_to_config
from torch import nn

from film_pip.grid import COMPASS

STOP = 4  # the fifth "move": the plan has ended
MOVES = 5


class GridVector(ModelMixin, ConfigMixin):
    @register_to_config
    def __init__(self, vocabulary_size: int, height: int, width: int, embed_dim: int = 4,
                 condition_channels: int = 16):
        super().__init__()
        self.labels = nn.Embedding(vocabulary_size + 1, embed_dim)
        self.directions = nn.Embedding(len(COMPASS) + 1, embed_dim)
        self.proj = nn.Sequential(nn.Linear(4 * embed_dim * height * width, condition_channels), nn.Mish())

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """(B, 4, H, W) uint8 ids -> (B, condition_channels)."""
        ids = obs.long()
        parts = [self.labels(ids[:, 0]), self.labels(ids[:, 1]), self.labels(ids[:, 2]),
                 self.directions(ids[:, 3].clamp(max=len(COMPASS)))]
        return self.proj(torch.cat(parts, -1).flatten(1))


class InverseDynamics(ModelMixin, ConfigMixin):
    """DD's move between two states: on the grid two cells (row, col in [-1, 1]) and logits over the four
    moves and stop; ``state_dim`` and ``actions`` set for another world (film_pip/planners/pick_place_dd.py)."""

    @register_to_config
    def __init__(self, hidden: int = 64, state_dim: int = 2, actions: int = MOVES):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(2 * state_dim, hidden), nn.Mish(), nn.Linear(hidden, hidden), nn.Mish(),
                                 nn.Linear(hidden, actions))

    def forward(self, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([a, b], -1))


def build_unet_1d(plan_channels: int, condition_channels: int, horizon: int,
                  block_out_channels: list[int]) -> UNet1DModel:
    """Diffuser's temporal UNet (diffusers' RL pipeline uses the same blocks)."""
    n = len(block_out_channels)
    return UNet1DModel(
        sample_size=horizon, in_channels=plan_channels + condition_channels, out_channels=plan_channels,
        down_block_types=("DownResnetBlock1D",) * n, up_block_types=("UpResnetBlock1D",) * (n - 1),
        mid_block_type="MidResTemporalBlock1D", out_block_type="OutConv1DBlock",
        block_out_channels=tuple(block_out_channels), time_embedding_type="positional",
        use_timestep_embedding=True, flip_sin_to_cos=False, freq_shift=1, act_fn="mish", layers_per_block=1,
        downsample_each_block=False)


def make_scheduler_1d() -> DDIMScheduler:
    return DDIMScheduler(num_train_timesteps=100, beta_schedule="squaredcos_cap_v2", prediction_type="sample",
                         clip_sample=True, clip_sample_range=1.0, set_alpha_to_one=True, timestep_spacing="trailing")


def plan_channels(kind: str) -> int:
    return MOVES if kind == "dp" else 2


def denoise_input(unet_in: torch.Tensor, condition: torch.Tensor) -> torch.Tensor:
    """(B, P, T) plan + (B, C) condition -> (B, P + C, T)."""
    return torch.cat([unet_in, condition.unsqueeze(-1).expand(-1, -1, unet_in.shape[-1])], 1)


def cells_to_unit(cells: torch.Tensor, height: int, width: int) -> torch.Tensor:
    """(..., 2) integer cells -> [-1, 1] per axis."""
    scale = torch.tensor([max(1, height - 1), max(1, width - 1)], dtype=torch.float32, device=cells.device)
    return cells.float() / scale * 2 - 1

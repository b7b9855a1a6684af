"""The PIP model (diffusers UNet2DConditionModel plus its small helpers) and its pipeline."""

from film_pip.models.modeling_pip import MapVectorEncoder, build_unet
from film_pip.models.pipeline_pip import PIPPipeline

__all__ = ["MapVectorEncoder", "PIPPipeline", "build_unet"]

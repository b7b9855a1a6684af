"""Text encoders (registry ``film_pip.text_encoders``): label embeddings for the canvas and token
embeddings of the instruction for cross-attention."""

from film_pip.text_encoders.base import TextEncoder, build_text_encoder

__all__ = ["TextEncoder", "build_text_encoder"]

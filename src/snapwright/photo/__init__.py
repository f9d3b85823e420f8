"""Modelling on oriented photos: the photogrammetric network and what is computed on its shots."""

from snapwright.photo.network import CAMERA_MODELS, Camera, Network, Shot

__all__ = ["CAMERA_MODELS", "Camera", "Network", "Shot"]

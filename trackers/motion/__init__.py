"""Motion models, one file each, registered by name (`get_motion_model("simcai")`)."""

from . import constvel, constvel_fit, learned  # noqa: F401  (registers)
from .base import MOTION_MODELS, MotionModel, MotionState, get_motion_model
from .rvo import RVO  # noqa: F401  (registers)
from .simcai import SimCAI  # noqa: F401  (registers)
from .socialforce import SocialForce  # noqa: F401  (registers)

__all__ = ["MOTION_MODELS", "MotionModel", "MotionState", "get_motion_model"]

"""Pedestrian prediction: where the people around a walker will walk (thesis §3.3).

* :class:`Predictor` (the protocol) and :class:`SceneContext` (walls, walkers, goals);
* :class:`ConstantVelocity`, the standard baseline;
* :class:`SocialForcePredictor`, Helbing & Molnar's social force model (thesis §9.4);
* :mod:`~sharewalk.prediction.evaluate`: the ETH/UCY protocol (observe 8 annotations,
  predict 12) and its ADE/FDE.
"""

from .base import Predictor, SceneContext, current_state
from .constant_velocity import ConstantVelocity, ConstantVelocityParams
from .evaluate import Scores, Tracks, Windows, evaluate, make_windows, windows_from_tracks
from .social_force import SocialForceParams, SocialForcePredictor

__all__ = [
    "ConstantVelocity", "ConstantVelocityParams", "Predictor", "SceneContext", "Scores", "SocialForceParams",
    "SocialForcePredictor", "Tracks", "Windows", "current_state", "evaluate", "make_windows", "windows_from_tracks",
]

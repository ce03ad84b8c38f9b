"""Geometry: angles, paths (lines, arcs, clothoid splines), projection, Frenet frames."""

from .angles import angle_diff, wrap_angle
from .frenet import (
    FrameCoordinates,
    advance_abscissa,
    dynamic_frame_rates,
    frame_coordinates,
    static_frame_rates,
)
from .path import DEFAULT_SPACING_M, Path, PathError, PathPoint, Piece, Projection

__all__ = [
    "DEFAULT_SPACING_M", "FrameCoordinates", "Path", "PathError", "PathPoint", "Piece",
    "Projection", "advance_abscissa", "angle_diff", "dynamic_frame_rates",
    "frame_coordinates", "static_frame_rates", "wrap_angle",
]

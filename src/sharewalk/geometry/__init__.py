"""Geometry: angles, paths (lines, arcs, clothoid splines), projection, Frenet frames,
polygon validation."""

from .angles import angle_diff, wrap_angle
from .frenet import (
    FrameCoordinates,
    advance_abscissa,
    dynamic_frame_rates,
    frame_coordinates,
    static_frame_rates,
)
from .path import DEFAULT_SPACING_M, Path, PathError, PathPoint, Piece, Projection
from .polygons import MAX_COORDINATE_M, PolygonError, validate_point, validate_polygon

__all__ = [
    "DEFAULT_SPACING_M", "MAX_COORDINATE_M", "FrameCoordinates", "Path", "PathError", "PathPoint", "Piece",
    "PolygonError", "Projection", "advance_abscissa", "angle_diff", "dynamic_frame_rates",
    "frame_coordinates", "static_frame_rates", "validate_point", "validate_polygon", "wrap_angle",
]

"""Plane geometry on numpy arrays, independent of the rest of nhplan: simple polygons (checks,
convex pieces, exact signed distances, hulls) in :mod:`.polygon`; ROS map_server occupancy maps
(reading, cells merged into rectangles) in :mod:`.occupancy`."""

from __future__ import annotations

from .polygon import (
    check_polygon,
    convex_hull,
    convex_pieces,
    disc_polygon,
    is_convex,
    point_distance,
    segments_distance,
    signed_area,
)

__all__ = [
    "check_polygon",
    "convex_hull",
    "convex_pieces",
    "disc_polygon",
    "is_convex",
    "point_distance",
    "segments_distance",
    "signed_area",
]

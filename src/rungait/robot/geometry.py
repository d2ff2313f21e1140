"""Plain geometry of the robot's parts, shared by the model and its writers (it imports nothing of them)."""

from __future__ import annotations

import math

__all__ = ["rectangle_mean_distance"]


def rectangle_mean_distance(half_x: float, half_y: float) -> float:
    """Mean distance k [m] of the points of a 2X × 2Y rectangle from its centre:
    k = (1/3)[d + X²/(2Y)·ln((Y + d)/X) + Y²/(2X)·ln((X + d)/Y)], d = √(X² + Y²)."""
    a, b = float(half_x), float(half_y)
    d = math.hypot(a, b)
    return (d + a * a / (2 * b) * math.log((b + d) / a) + b * b / (2 * a) * math.log((a + d) / b)) / 3.0

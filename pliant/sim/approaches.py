"""The ways a hand may come to a handle's bar, and the grasp frame of each.

A handle frame has x into the device front and z along the bar (``docs/conventions.md``). The
set-up (:mod:`pliant.sim.stance`) tries each approach in the order of :data:`APPROACHES`.
"""

from __future__ import annotations

import math

import numpy as np

from pliant.errors import ParameterError

APPROACHES = ("front", "above", "below", "side", "oblique")
"""The ways the hand may come to the handle, in the order ``auto`` tries them."""

OBLIQUE_RAD = (math.pi / 6.0, math.pi / 3.0)
"""The ``oblique`` approaches: the front one turned about the bar by ± these angles [rad]. An
oven door's bar turns 80° about itself as the door falls open: grasped from the front the hand
ends pointing up from under the leaf, near the floor; grasped from above-front it ends
pointing forward-up."""


def approach_directions(R_handle: np.ndarray, approach: str) -> list[np.ndarray]:
    """The grasp's approach directions (unit, world, perpendicular to the bar) for a handle.

    The handle frame ``R_handle`` (3, 3) has x into the device front and z along the bar.
    ``front``: along x; ``above`` / ``below``: world down / up, made perpendicular to the bar
    (none for a vertical bar); ``side``: along the front, both ways (``±y``, horizontal enough
    only); ``oblique``: x turned about the bar by ± each of :data:`OBLIQUE_RAD`, between front
    and above or below (none for a vertical bar, as for those: a person holds a cupboard door's
    upright bar from the front). Approaches steeper than 60° from what they name are left out.
    """
    x_h, y_h, bar = R_handle[:, 0], R_handle[:, 1], R_handle[:, 2]
    if approach == "front":
        return [x_h.copy()]
    if approach in ("above", "below"):
        v = np.array([0.0, 0.0, -1.0 if approach == "above" else 1.0])
        a = v - (v @ bar) * bar
        norm = float(np.linalg.norm(a))
        return [a / norm] if norm >= 0.5 else []
    if approach == "side":
        return [sign * y_h for sign in (1.0, -1.0) if math.hypot(*y_h[:2]) >= 0.5]
    if approach == "oblique":
        if math.hypot(*bar[:2]) < 0.5:
            return []
        return [
            math.cos(angle) * x_h + sign * math.sin(angle) * y_h
            for angle in OBLIQUE_RAD
            for sign in (1.0, -1.0)
        ]
    raise ParameterError(
        f"approach must be one of {', '.join(APPROACHES)} or auto, got {approach!r}"
    )


def grasp_frame(a: np.ndarray, bar: np.ndarray) -> np.ndarray:
    """The grasp frame (3, 3) approaching along ``a`` with its z along ``bar`` (both unit, ⟂)."""
    return np.column_stack([a, np.cross(bar, a), bar])

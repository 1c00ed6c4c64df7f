"""Articulation models of a one-DoF mechanism fitted to the hand's path: a circle or a line.

A hinged mechanism moves its handle on a circle about the hinge axis, a sliding one on a line
(Sec. I: "restriction of movement to one-DoF manifolds"). :func:`fit_path` fits one or the other
to a short stretch of measured path, as the equilibrium point control of Jain and Kemp
(Humanoids 2009) does; :class:`pliant.control.strategies.PathFitDirection` steers along its
tangent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Ratio of the second to the first singular value of the centred path points below which the
#: points are collinear to round-off and no plane (hence no circle) is defined.
COLLINEAR_RATIO = 1e-9

#: A circle is fitted to the path only if it brings the RMS distance of the points down to less
#: than the line's divided by this: curvature the noise could have made is not believed.
CURVATURE_SIGNIFICANCE = 2.0


@dataclass(frozen=True, eq=False)
class Circle:
    """A circle in 3-D fitted to a path, its axis oriented along the motion.

    Attributes:
        centre: centre, shape (3,) [m].
        axis: unit normal of the circle's plane, oriented so that ``axis × (p − centre)``
            points along the motion, shape (3,).
        radius_m: radius [m].
    """

    centre: np.ndarray
    axis: np.ndarray
    radius_m: float


@dataclass(frozen=True, eq=False)
class Line:
    """A straight path: its unit direction, oriented along the motion, shape (3,), read-only."""

    direction: np.ndarray


def fit_path(points: np.ndarray, max_radius_m: float) -> Circle | Line:
    """Fit a circle, or a line, to a path given oldest point first (:class:`PathFitDirection`).

    Plane: the least-squares plane through the centred points, spanned by the right singular
    vectors e1, e2 of the two largest singular values; the circle's axis is ±(e1 × e2). Circle: in
    the plane's coordinates ``(u, w)``, Kåsa's algebraic fit, the linear least squares
    ``2 a u + 2 b w + c = u² + w²`` with centre ``(a, b)`` and radius ``√(c + a² + b²)``
    (I. Kåsa, IEEE Trans. Instrum. Meas. 25(1), 1976), in centred coordinates so that it is well
    conditioned. Line: the principal direction (first right singular vector).

    The circle is kept only if (i) the points are not collinear to round-off (the second
    singular value exceeds :data:`COLLINEAR_RATIO` times the first), (ii) its radius is at most
    ``max_radius_m`` and (iii) its curvature is significant: its RMS distance to the points is
    below ``1 /`` :data:`CURVATURE_SIGNIFICANCE` of the line's. Otherwise the line is returned:
    a circle fitted to noise around a short, nearly straight path lies in an arbitrary plane
    and its tangent is not to be trusted, while the line's is at worst half the arc's angle off.

    Orientation: the line's direction, or the circle's tangent at the newest point, has a
    non-negative component along the chord from the oldest to the newest point.

    Args:
        points: the path, shape (n, 3) with n >= 3 [m], oldest first, finite.
        max_radius_m: largest radius accepted as a circle [m], > 0.

    Returns:
        The :class:`Circle` or :class:`Line`.
    """
    centroid = points.mean(axis=0)  # (3,)
    centred = points - centroid  # (n, 3)
    _, singular, vt = np.linalg.svd(centred, full_matrices=False)  # vt rows: e1, e2, normal
    chord = points[-1] - points[0]  # (3,)
    if singular[1] > COLLINEAR_RATIO * singular[0]:
        uw = centred @ vt[:2].T  # (n, 2) in-plane coordinates [m]
        design = np.column_stack((2.0 * uw, np.ones(len(points))))  # (n, 3)
        (a, b, c), *_ = np.linalg.lstsq(design, (uw * uw).sum(axis=1))
        radius_sq = c + a * a + b * b
        if 0.0 < radius_sq <= max_radius_m**2:
            radius = math.sqrt(radius_sq)
            radial = np.hypot(uw[:, 0] - a, uw[:, 1] - b) - radius  # (n,) in-plane residuals
            circle_sq = float(radial @ radial) + singular[2] ** 2
            line_sq = singular[1] ** 2 + singular[2] ** 2
            if line_sq > CURVATURE_SIGNIFICANCE**2 * circle_sq:
                centre = centroid + a * vt[0] + b * vt[1]
                # For the axis e1 × e2 the tangent at the newest point (u, w) from the centre is
                # u e2 − w e1; flip the axis if that opposes the chord.
                (x1, y1, z1), (x2, y2, z2) = vt[0].tolist(), vt[1].tolist()
                axis = np.array((y1 * z2 - z1 * y2, z1 * x2 - x1 * z2, x1 * y2 - y1 * x2))
                u, w = uw[-1, 0] - a, uw[-1, 1] - b
                if float((u * vt[1] - w * vt[0]) @ chord) < 0.0:
                    axis = -axis
                return Circle(centre, axis, radius)
    direction = vt[0] if float(vt[0] @ chord) >= 0.0 else -vt[0]
    direction = np.array(direction)
    direction.setflags(write=False)
    return Line(direction)

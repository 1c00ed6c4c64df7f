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
from typing import NamedTuple

import numpy as np

from pliant.control.checks import frozen
from pliant.errors import ParameterError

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


# ------------------------------------------------------------- fits with their uncertainty


class LineFit(NamedTuple):
    """A straight line fitted to path points (total least squares), with its uncertainty.

    Uncertainties are one standard deviation under isotropic Gaussian noise of standard
    deviation ``noise_m`` on the points across the line (two components per point).
    """

    point_m: np.ndarray  # (3,) the points' centroid, a point of the line [m]
    direction: np.ndarray  # (3,) unit direction, oriented along the newest motion
    direction_std_rad: float  # RMS angle of the direction's error (both components) [rad]
    point_std_m: float  # RMS error of point_m across the line (both components) [m]
    rss_m2: float  # Σ squared distances of the points from the line [m²]
    noise_m: float  # the noise estimated from the residuals, >= the floor given [m]


class CircleFit(NamedTuple):
    """A circle fitted to path points (best plane, then the geometric circle in it), with its
    uncertainty: one standard deviation under isotropic Gaussian noise of ``noise_m`` on the
    points across the circle (in its plane and along its axis)."""

    centre_m: np.ndarray  # (3,) centre [m]
    axis: np.ndarray  # (3,) unit normal of the plane, axis × (p − centre) along the newest motion
    radius_m: float  # radius [m]
    centre_std_m: float  # RMS error of the centre (all three components) [m]
    axis_std_rad: float  # RMS angle of the axis's error (both components) [rad]
    radius_std_m: float  # [m]
    rss_m2: float  # Σ squared distances of the points from the circle [m²]
    noise_m: float  # the noise estimated from the residuals, >= the floor given [m]


class PathModels(NamedTuple):
    """Both models of a path and the evidence between them (:func:`fit_models`)."""

    line: LineFit
    circle: CircleFit | None  # None: the points are collinear or the circle degenerate
    curvature_m_inv: float  # |k̂|, the path's curvature as a parabola [1/m]
    curvature_std_m_inv: float  # σ_κ, how well the path resolves a curvature (inf: not) [1/m]
    log_bayes_factor: (
        float  # ln p(points | revolute) / p(points | prismatic); <= 0 without a circle
    )


GAUSS_NEWTON_ITERATIONS = 20
"""Most Gauss–Newton steps of the geometric circle fit; it stops earlier once a step moves the
centre and the radius by less than :data:`GAUSS_NEWTON_TOLERANCE` of the radius."""

GAUSS_NEWTON_TOLERANCE = 1e-8

LARGEST_RADIUS_M = 1e4
"""A fitted circle larger than this is no circle (a straight path to the float precision)."""

_UNIT_GRID = np.linspace(0.0, 1.0, 65)  # each of the two grids of the evidence integral, on [0, 1]


def _newest_step(points: np.ndarray) -> np.ndarray:
    """The last step of the path, newest minus the point before, shape (3,) [m]."""
    return points[-1] - points[-2]


def _inverse3(m: np.ndarray) -> np.ndarray | None:
    """The inverse of a symmetric positive definite (3, 3) matrix by its adjugate, on Python
    floats (``np.linalg.inv`` costs 8 µs a call); None if it is singular (determinant not
    above 1e-12 of the product of its diagonal)."""
    (a, b, c), (_, d, e), (_, _, f) = m.tolist()
    c00, c01, c02 = d * f - e * e, c * e - b * f, b * e - c * d
    det = a * c00 + b * c01 + c * c02
    if not det > 1e-12 * a * d * f:
        return None
    return (
        np.array(
            (
                (c00, c01, c02),
                (c01, a * f - c * c, b * c - a * e),
                (c02, b * c - a * e, a * d - b * b),
            )
        )
        / det
    )


def _residuals(
    uw: np.ndarray, a: float, b: float, radius: float
) -> tuple[np.ndarray, np.ndarray] | None:
    """Radial residuals ``‖(u, w) − (a, b)‖ − R`` (n,) of the plane points ``uw`` (n, 2) and
    their Jacobian in (a, b, R) (n, 3); None if a point is at the centre."""
    du, dw = uw[:, 0] - a, uw[:, 1] - b  # (n,)
    rho = np.hypot(du, dw)  # (n,)
    if rho.min() <= 0.0:
        return None
    jac = np.empty((len(uw), 3))
    jac[:, 0] = -du / rho
    jac[:, 1] = -dw / rho
    jac[:, 2] = -1.0
    return rho - radius, jac


def _geometric_circle(uw: np.ndarray) -> tuple[float, float, float, np.ndarray] | None:
    """The circle of least squared distances to the plane points ``uw`` (n, 2) [m].

    Kåsa's algebraic fit (:func:`fit_path`) starts Gauss–Newton on the residuals
    ``‖(u, w) − (a, b)‖ − R`` (the geometric fit: Kåsa's is biased towards small radii on short
    noisy arcs; N. Chernov, *Circular and Linear Regression*, CRC 2010, ch. 4–5). Normal
    equations (3 × 3) throughout: cheaper than a least-squares solver on 64 points.

    Returns:
        ``(a, b, R, (JᵀJ)⁻¹)``: centre and radius [m], and the inverse (3, 3) normal matrix
        of the residuals' Jacobian in (a, b, R) at the solution; None when the fit degenerates (no
        positive radius, a point at the centre, a radius beyond :data:`LARGEST_RADIUS_M`, a
        singular normal matrix).
    """
    design = np.empty((len(uw), 3))
    design[:, :2] = 2.0 * uw
    design[:, 2] = 1.0
    inverse = _inverse3(design.T @ design)
    if inverse is None:
        return None
    a, b, c = (inverse @ (design.T @ (uw * uw).sum(axis=1))).tolist()
    radius_sq = c + a * a + b * b
    if not 0.0 < radius_sq < LARGEST_RADIUS_M**2:
        return None
    radius = math.sqrt(radius_sq)
    inverse = None
    for _ in range(GAUSS_NEWTON_ITERATIONS):
        found = _residuals(uw, a, b, radius)
        inverse = None if found is None else _inverse3(found[1].T @ found[1])
        if found is None or inverse is None:
            return None
        da, db, dr = (inverse @ -(found[1].T @ found[0])).tolist()
        a, b, radius = a + da, b + db, radius + dr
        if not 0.0 < radius < LARGEST_RADIUS_M:
            return None
        if max(abs(da), abs(db), abs(dr)) <= GAUSS_NEWTON_TOLERANCE * radius:
            break
    # (JᵀJ)⁻¹ of the last step: at the solution to within the tolerance
    return a, b, radius, inverse


# Abramowitz & Stegun, Handbook of Mathematical Functions (1964), 9.8.1 and 9.8.2: I₀(x) for
# x <= 3.75 (in (x / 3.75)², relative error < 1.6e-7) and √x e^(−x) I₀(x) for x >= 3.75 (in
# 3.75 / x, absolute error < 1.9e-7), highest power first.
_I0_SMALL = (0.0045813, 0.0360768, 0.2659732, 1.2067492, 3.0899424, 3.5156229, 1.0)
_I0_LARGE = (
    0.00392377,
    -0.01647633,
    0.02635537,
    -0.02057706,
    0.00916281,
    -0.00157565,
    0.00225319,
    0.01328592,
    0.39894228,
)


def _horner(coefficients: tuple[float, ...], x: np.ndarray) -> np.ndarray:
    """The polynomial of ``coefficients`` (highest power first) at ``x``, by Horner's rule."""
    value = np.full_like(x, coefficients[0])
    for coefficient in coefficients[1:]:
        value *= x
        value += coefficient
    return value


def log_i0e(x: np.ndarray) -> np.ndarray:
    """ln(I₀(x) e^(−x)) for x >= 0, shape of ``x``: the exponentially scaled modified Bessel
    function of order 0 (A&S 9.8.1–9.8.2; ``np.i0`` costs 100 µs on 130 values, this 15)."""
    t = np.minimum(x, 3.75) / 3.75
    small = np.log(_horner(_I0_SMALL, t * t)) - x
    big = np.maximum(x, 3.75)
    large = np.log(_horner(_I0_LARGE, 3.75 / big)) - 0.5 * np.log(big)
    return np.where(x <= 3.75, small, large)


def _log_curvature_evidence(kappa: float, std: float, low: float, high: float) -> float:
    """ln of the prior-averaged likelihood of a curvature, relative to its best value.

    The curvature vector k (2-D, across the path) has the Gaussian likelihood
    ``exp(−‖k − k̂‖² / 2σ_κ²)`` about its estimate (|k̂| = ``kappa``, σ_κ = ``std``). A
    revolute's prior is uniform in the direction of k and log-uniform in |k| over [``low``,
    ``high``] (as in the radius 1 / |k|: no scale preferred). Averaged over the direction the
    Gaussian is a Bessel function, and the value is

        ln ∫ exp(−(ρ − κ̂)² / 2σ_κ²) I₀e(ρ κ̂ / σ_κ²) dρ / (ρ ln(high / low)),  ρ ∈ [low, high],

    by the trapezoid rule in ln ρ on a geometric grid over the range and an even one within
    8 σ_κ of the point of the range nearest κ̂, in logarithms (no underflow).
    """
    var = std * std
    nearest = min(max(kappa, low), high)
    near_low, near_high = max(low, nearest - 8.0 * std), min(high, nearest + 8.0 * std)
    nodes = np.concatenate(
        (low * (high / low) ** _UNIT_GRID, near_low + (near_high - near_low) * _UNIT_GRID)
    )
    nodes.sort()
    log_f = -((nodes - kappa) ** 2) / (2.0 * var) + log_i0e(nodes * (kappa / var))
    peak = float(log_f.max())
    f = np.exp(log_f - peak)
    # dρ / ρ = d ln ρ: the trapezoid rule in ln ρ is exact for a flat likelihood
    integral = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(np.log(nodes))))
    return peak + math.log(integral / math.log(high / low))


def _curvature(centred: np.ndarray, vt: np.ndarray, min_noise_m: float) -> tuple[float, float]:
    """The path's curvature and how well it is resolved: (|k̂|, σ_κ) [1/m].

    The parabola ``(v, h) = c₀ + c₁ s + k s² / 2`` fitted by linear least squares to the
    coordinates across the path (e2, e3) against the path coordinate s along e1, in
    ``x = s / rms(s)`` for conditioning; its noise ``σ̂² = RSS / (2n − 6)`` floored at
    ``min_noise_m``, and ``σ_κ = σ̂ √[(XᵀX)⁻¹]₃₃ / rms(s)²`` for each of k's two components.
    σ_κ is infinite when the points do not resolve a parabola (all at one or two values of s).
    """
    n = len(centred)
    local = centred @ vt.T  # (n, 3): s, v, h
    along = local[:, 0]
    scale = math.sqrt(float(along @ along) / n)  # rms(s) [m]
    if scale <= 0.0:
        return 0.0, math.inf
    x = along / scale
    design = np.empty((n, 3))
    design[:, 0] = 1.0
    design[:, 1] = x
    design[:, 2] = 0.5 * x * x
    inverse = _inverse3(design.T @ design)
    if inverse is None:
        return 0.0, math.inf
    coefficients = inverse @ (design.T @ local[:, 1:])  # (3, 2)
    residual = local[:, 1:] - design @ coefficients  # (n, 2)
    noise = max(min_noise_m, math.sqrt(float((residual * residual).sum()) / (2 * n - 6)))
    kappa = math.hypot(*coefficients[2].tolist()) / scale**2
    return kappa, noise * math.sqrt(float(inverse[2, 2])) / scale**2


def fit_models(
    points: np.ndarray, min_noise_m: float, min_radius_m: float, max_radius_m: float
) -> PathModels:
    """A line and a circle fitted to a path, and the Bayes factor of revolute over prismatic.

    Line: the principal direction of the centred points (SVD, right singular vector e1); its
    residual is the squared distance across it, ``σ₂² + σ₃²`` (singular values σ₁ ≥ σ₂ ≥ σ₃).
    Circle: the least-squares plane (e1, e2), Kåsa's fit in it refined by Gauss–Newton to the
    geometric circle (:func:`_geometric_circle`); its residual is the in-plane distance to the
    circle plus ``σ₃²`` out of the plane. Each model estimates the noise from its own residual,
    ``σ̂² = RSS / (2n − k)`` (two residual components per point; k = 4 parameters for a line,
    6 for a circle), floored at ``min_noise_m``, and states its uncertainty from the
    linearised covariance ``σ̂² (JᵀJ)⁻¹``: the circle's (a, b, R) from the Gauss–Newton
    Jacobian, its axis from the plane's tilt (variances ``σ̂² / σ₁²`` and ``σ̂² / σ₂²``), the
    line's direction ``σ̂² / σ₁²`` per component.

    Model selection after Sturm, Stachniss and Burgard (*A probabilistic framework for
    learning kinematic models of articulated objects*, JAIR 41, 2011), who compare the
    models' likelihoods penalised for their parameters (BIC). Here the comparison is that of
    two nested linear-Gaussian models, exact: a line, and the parabola that adds a curvature
    vector k (2-D, across the path) to it, the local form of any circle (:func:`_curvature`:
    its estimate k̂ and standard deviation σ_κ). With a revolute's prior uniform in the
    direction of k and log-uniform in |k| over [1 / ``max_radius_m``, 1 / ``min_radius_m``]::

        ln B = |k̂|² / 2σ_κ² + ln ⟨exp(−‖k − k̂‖² / 2σ_κ²)⟩_prior

    (the first term is ``(RSS_line − RSS_parabola) / 2σ̂²``, the second the Occam factor,
    :func:`_log_curvature_evidence`). Unlike BIC's ``k ln n`` this tends to 0 (no preference)
    when the path is too short to show any curvature of the prior (σ_κ far above
    ``1 / min_radius_m``), and it counts a curvature far below any hinged furniture's (a
    drawer whose hand path bends by a millimetre over its travel) as evidence for a line. The
    parabola only decides the type: the circle's geometry comes from the circle fit, exact on
    long arcs where the parabola is not (there k̂ is larger than 1/R, and B only larger).

    Orientation: the line's direction and the circle's tangent at the newest point have a
    non-negative component along the path's last step (newest point minus the one before).

    Args:
        points: the path, shape (n, 3) with n >= 4 [m], oldest first, finite.
        min_noise_m: floor of the noise estimates [m], > 0 (points fitted exactly are not
            taken as exact).
        min_radius_m: smallest radius a revolute may have [m], > 0.
        max_radius_m: largest radius a revolute may have [m], > ``min_radius_m``.

    Returns:
        The two fits and the evidence (:class:`PathModels`).

    Raises:
        ParameterError: ``points`` not of shape (n, 3) with n >= 4, or not finite.
    """
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 4:
        raise ParameterError(f"points must be of shape (n, 3) with n >= 4, got {points.shape}")
    if not np.isfinite(points).all():
        raise ParameterError("points must be finite")
    n = len(points)
    centroid = points.mean(axis=0)  # (3,)
    centred = points - centroid  # (n, 3)
    _, singular, vt = np.linalg.svd(centred, full_matrices=False)  # vt rows: e1, e2, normal
    s1, s2, s3 = (float(value) for value in singular)
    step = _newest_step(points)
    direction = vt[0] if float(vt[0] @ step) >= 0.0 else -vt[0]
    line_rss = s2 * s2 + s3 * s3
    line_noise = max(min_noise_m, math.sqrt(line_rss / (2 * n - 4)))
    line = LineFit(
        point_m=frozen(centroid),
        direction=frozen(direction),
        direction_std_rad=line_noise * math.sqrt(2.0) / s1 if s1 > 0.0 else math.inf,
        point_std_m=line_noise * math.sqrt(2.0 / n),
        rss_m2=line_rss,
        noise_m=line_noise,
    )
    circle = None
    if s2 > COLLINEAR_RATIO * s1:
        uw = centred @ vt[:2].T  # (n, 2) in-plane coordinates [m]
        solved = _geometric_circle(uw)
        if solved is not None:
            a, b, radius, inverse = solved
            radial = np.hypot(uw[:, 0] - a, uw[:, 1] - b) - radius  # (n,)
            rss = float(radial @ radial) + s3 * s3
            noise = max(min_noise_m, math.sqrt(rss / (2 * n - 6)))
            cov = noise * noise * inverse  # (3, 3) of (a, b, R)
            (x1, y1, z1), (x2, y2, z2) = vt[0].tolist(), vt[1].tolist()
            axis = np.array((y1 * z2 - z1 * y2, z1 * x2 - x1 * z2, x1 * y2 - y1 * x2))  # e1 × e2
            u, w = uw[-1, 0] - a, uw[-1, 1] - b  # the newest point from the centre
            if float((u * vt[1] - w * vt[0]) @ step) < 0.0:
                axis = -axis
            circle = CircleFit(
                centre_m=frozen(centroid + a * vt[0] + b * vt[1]),
                axis=frozen(axis),
                radius_m=radius,
                centre_std_m=math.sqrt(cov[0, 0] + cov[1, 1] + noise * noise / n),
                axis_std_rad=noise * math.sqrt(1.0 / (s1 * s1) + 1.0 / (s2 * s2)),
                radius_std_m=math.sqrt(cov[2, 2]),
                rss_m2=rss,
                noise_m=noise,
            )
    kappa, curvature_std = _curvature(centred, vt, min_noise_m)
    log_b = 0.0  # a path that resolves no curvature says nothing
    if math.isfinite(curvature_std):
        gain = 0.5 * (kappa / curvature_std) ** 2  # (RSS_line − RSS_parabola) / 2σ̂²
        low, high = 1.0 / max_radius_m, 1.0 / min_radius_m
        log_b = gain + _log_curvature_evidence(kappa, curvature_std, low, high)
    if circle is None:  # no circle, no revolute to describe: the evidence can only say line
        log_b = min(log_b, 0.0)
    return PathModels(line, circle, kappa, curvature_std, log_b)

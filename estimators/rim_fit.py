"""The circle through probed contact points: where a cup's rim is (paper 000, Fig. 9 bottom).

Each probing collision gives one contact point on the rim's outline in the finger's plane. With the
cup's radius R known (a known object, unknown placement) the centre c minimises
Σ (|p_i - c| - R_i)², two unknowns, R_i = R + e_i with e_i how far point i lies from the surface (the
phalanx radius for a closed-form centre-line point, else 0). Two points already fix c up to a
mirror image; `ahead` picks the image on the far side of the points, where an object the hand ran
into must be. Without R (radius=None), c and R are both fitted: Kåsa's algebraic fit, refined by
Gauss-Newton on the geometric residuals; it needs three points spread round the rim and is far less
certain from a short arc.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike

from contactkit.common.validation import as_matrix, as_scalar, as_vector, finite_result


@dataclasses.dataclass(frozen=True)
class RimFit:
    """A fitted circle: centre (m, 2), radius (m), rms of the geometric residuals (m)."""

    centre: np.ndarray
    radius: float
    rms: float


def _gauss_newton(points, c, radii, fit_radius: bool, iterations: int = 50):
    """Refines centre c (and, if `fit_radius`, one common radius) on |p_i - c| - R_i."""
    R = float(np.mean(radii))
    for _ in range(iterations):
        d = points - c
        dist = np.linalg.norm(d, axis=1)
        if np.any(dist == 0.0):
            break
        u = d / dist[:, None]
        residual = dist - (R if fit_radius else radii)
        J = -u if not fit_radius else np.column_stack([-u, -np.ones(len(points))])
        step, *_ = np.linalg.lstsq(J, -residual, rcond=None)
        c = c + step[:2]
        if fit_radius:
            R += step[2]
        if np.linalg.norm(step) < 1e-13:
            break
    return c, R


def fit_circle(
    points: ArrayLike, radius: float | None = None, offsets: ArrayLike | None = None, ahead: ArrayLike | None = None
) -> RimFit:
    """The circle through `points` (k, 2) (m, world plane).

    The fit runs on coordinates scaled to a largest magnitude of 1 (circles scale with their
    points), so no sum of squares overflows; a circle beyond float range raises ValueError.

    Args:
        points: the contact points.
        radius: the known radius R (m), or None to fit it (needs three points, not collinear).
        offsets: per point, e_i (m, >= 0); default zeros. Only with a known radius.
        ahead: with a known radius (required there), a direction (2) from the points towards the
            centre, e.g. the direction the hand moved when it touched: it picks between the two
            circles through two points.
    """
    points = as_matrix(points, "points", None, 2)
    size = float(np.max(np.abs(points))) if points.size else 0.0
    if radius is not None:
        size = max(size, as_scalar(radius, "radius", low=0.0, low_inclusive=False))
    if offsets is not None:
        size = max(size, float(np.max(np.abs(as_vector(offsets, "offsets", len(points))), initial=0.0)))
    size = size if size > 0.0 else 1.0
    with np.errstate(under="ignore"):
        fit = _fit_unit(
            points / size,
            None if radius is None else float(radius) / size,
            None if offsets is None else np.asarray(offsets, dtype=float) / size,
            ahead,
        )
    with np.errstate(over="ignore"):
        centre, fitted, rms = fit.centre * size, fit.radius * size, fit.rms * size
    finite_result(np.r_[centre, fitted, rms], "points", "the circle")
    return RimFit(centre, float(fitted) if radius is None else float(radius), float(rms))


def _fit_unit(points, radius, offsets, ahead) -> RimFit:
    """`fit_circle` on points of magnitude at most 1 (arguments checked there)."""
    if radius is None:
        if offsets is not None:
            raise ValueError("offsets: only with a known radius")
        if len(points) < 3:
            raise ValueError(f"points: fitting the radius needs at least 3 points, got {len(points)}")
        A = np.column_stack([2.0 * points, np.ones(len(points))])
        if np.linalg.matrix_rank(A) < 3:
            raise ValueError("points: collinear; no circle passes through them")
        (cx, cy, k), *_ = np.linalg.lstsq(A, np.sum(points**2, axis=1), rcond=None)
        c0 = np.array([cx, cy])
        c, R = _gauss_newton(points, c0, np.full(len(points), np.sqrt(k + c0 @ c0)), True)
        residual = np.linalg.norm(points - c, axis=1) - R
        return RimFit(c, float(R), float(np.sqrt(np.mean(residual**2))))
    R = as_scalar(radius, "radius", low=0.0, low_inclusive=False)
    e = np.zeros(len(points)) if offsets is None else as_vector(offsets, "offsets", len(points))
    if np.any(e < 0):
        raise ValueError(f"offsets: expected non-negative values, got {e!r}")
    if len(points) < 2:
        raise ValueError(f"points: a known radius needs at least 2 points, got {len(points)}")
    if ahead is None:
        raise ValueError("ahead: a known radius needs the direction towards the centre")
    radii = R + e
    c0 = _two_point_centre(points, radii, as_vector(ahead, "ahead", 2))
    c, _ = _gauss_newton(points, c0, radii, False)
    residual = np.linalg.norm(points - c, axis=1) - radii
    return RimFit(c, R, float(np.sqrt(np.mean(residual**2))))


def _two_point_centre(points, radii, ahead) -> np.ndarray:
    """A starting centre from the two points farthest apart: on their bisector, at the mean radius,
    on the `ahead` side (the circle may not reach both; then the chord's midpoint)."""
    gaps = np.linalg.norm(points[:, None, :] - points[None, :, :], axis=2)
    i, j = np.unravel_index(int(np.argmax(gaps)), gaps.shape)
    a, b = points[i], points[j]
    half = 0.5 * float(gaps[i, j])
    if half == 0.0:
        raise ValueError("points: all equal; they do not fix a circle")
    normal = np.array([-(b - a)[1], (b - a)[0]]) / (2.0 * half)
    if normal @ ahead < 0:
        normal = -normal
    R = float(np.mean(radii[[i, j]]))
    return 0.5 * (a + b) + np.sqrt(max(R * R - half * half, 0.0)) * normal

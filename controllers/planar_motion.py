"""The hand's motions in its plane: a saturated proportional step towards a target pose.

The demos of paper 000 (Fig. 9) move the hand in the finger's plane only: along the forearm
axis, sideways, and holding the heading. Every supervisor command goes through
`spatial_velocity_toward`, which returns the spatial velocity V_WH = [ω; v] of the hand frame H
that moves the chain base B towards a planar target (x, y, θ), saturated at the given speeds, so a
far target gives motion at constant speed and a near one a smooth stop.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from contactkit.common.validation import as_scalar, as_vector
from contactkit.controllers.differential_ik import saturate_spatial_velocity_unchecked


def wrap_angle(angle: float) -> float:
    """The angle (rad) in [-π, π)."""
    return float((angle + np.pi) % (2.0 * np.pi) - np.pi)


def spatial_velocity_toward(
    pose_B: ArrayLike,
    target: ArrayLike,
    p_HB_W: ArrayLike,
    max_speed: float,
    gain: float = 4.0,
    max_angular_speed: float = 0.5,
    angular_gain: float = 4.0,
) -> np.ndarray:
    """V_WH (6: [ω; v], world, rad/s and m/s) that drives B's planar pose towards `target`.

    v_B = gain·(target - p_B) and ω_z = angular_gain·(θ_target - θ), each saturated; the hand
    frame's velocity follows as v_H = v_B - ω × p_HB, saturated again so that H too stays within
    `max_speed` (while the heading is being corrected, B then moves a little slower).

    Args:
        pose_B: (x, y, θ) of the chain base B in the world plane (m, rad).
        target: the target (x, y, θ) (m, rad).
        p_HB_W: B's position relative to H, in the world (m, 3 or 2 entries; only x, y are used).
        max_speed: the translational speed limit (m/s).
        gain: position gain (1/s); 4/s settles a stop in about a second.
        max_angular_speed: heading-rate limit (rad/s).
        angular_gain: heading gain (1/s).
    """
    pose_B = as_vector(pose_B, "pose_B", 3)
    target = as_vector(target, "target", 3)
    r = as_vector(p_HB_W, "p_HB_W")[:2]
    max_speed = as_scalar(max_speed, "max_speed", low=0.0)
    max_angular_speed = as_scalar(max_angular_speed, "max_angular_speed", low=0.0)
    as_scalar(gain, "gain", low=0.0)
    as_scalar(angular_gain, "angular_gain", low=0.0)
    return velocity_toward_unchecked(pose_B, target, r, max_speed, gain, max_angular_speed, angular_gain)


def velocity_toward_unchecked(
    pose_B: np.ndarray,
    target: Sequence[float] | np.ndarray,
    p_HB_W: np.ndarray,
    max_speed: float,
    gain: float,
    max_angular_speed: float,
    angular_gain: float,
) -> np.ndarray:
    """`spatial_velocity_toward` without the argument checks, for a supervisor's update loop
    whose inputs its ports have already checked."""
    v_B = gain * (np.asarray(target[:2]) - pose_B[:2])
    omega = angular_gain * wrap_angle(target[2] - pose_B[2])
    V = saturate_spatial_velocity_unchecked([0.0, 0.0, omega, v_B[0], v_B[1], 0.0], max_speed, max_angular_speed)
    # v_B = v_H + ω ẑ × r  =>  v_H = v_B - ω (-r_y, r_x).
    V[3] += V[2] * p_HB_W[1]
    V[4] -= V[2] * p_HB_W[0]
    return saturate_spatial_velocity_unchecked(V, max_speed, max_angular_speed)  # H's speed within the limit too

"""The Shadow middle finger of paper 000 as a `CompliantChain`, read from its URDF.

The URDF carries no springs (the station makes each joint's actuator the spring), so the
stiffness is paper 000's Table 2 and the rest posture the exploratory posture of Section IV, the
posture the station's springs hold (`contactkit.models.shadow_finger`).
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

from contactkit.estimators.chain import CompliantChain
from contactkit.estimators.model_based import ModelBasedConfig, ModelBasedScorer
from contactkit.models import model_url, shadow_finger

if TYPE_CHECKING:
    from numpy.typing import ArrayLike


@functools.cache
def shadow_finger_chain() -> CompliantChain:
    """The finger's chain (wrist, MFJ3, MFJ2, MFJ1), its base frame B at the wrist joint in the
    forearm frame; the forearm's outline is its `base_shapes`."""
    return CompliantChain.from_file(
        model_url("shadow_middle_finger.urdf"),
        shadow_finger.JOINT_NAMES,
        stiffness=shadow_finger.STIFFNESS,
        rest_posture=shadow_finger.EXPLORATORY_POSTURE,
    )


def shadow_finger_model_based(stiffness: ArrayLike | None, config: ModelBasedConfig | None = None) -> ModelBasedScorer:
    """The model-based estimator's pure core for the finger with the given (identified) stiffness (N·m/rad)."""
    return ModelBasedScorer(shadow_finger_chain(), stiffness, config)

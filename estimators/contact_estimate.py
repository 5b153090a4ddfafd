"""The result every contact-location estimator returns, whatever its method."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike


@dataclasses.dataclass(frozen=True)
class ContactEstimate:
    """One estimate of a single contact on a planar chain.

    Attributes:
        link: index of the link in contact in the chain (link i is turned by joint i, base to
            tip; `CompliantChain`), or None.
        distance: distance (m) from joint `link` along the link's axis to the contact.
        point: the contact's location (m), chain base frame B (x, y). For the closed-form
            model this is on the link's centre line, where the paper's line-chain model puts it.
        force: the external force on the chain (N), chain base frame B; NaN where the method
            gives none (the empirical model).
        residual: how badly the method's model explains the data (units per method).
        determinate: False when the method could not place the contact (the paper's
            "indeterminate" row of Tables 3-5).
        confidence: in [0, 1] where the method gives one (the model-based estimator), else NaN.
    """

    link: int | None
    distance: float
    point: np.ndarray
    force: np.ndarray
    residual: float
    determinate: bool
    confidence: float = float("nan")

    VECTOR_SIZE: ClassVar[int] = 9

    def to_vector(self) -> np.ndarray:
        """[link (-1 = None), distance, point (2), force (2), residual, determinate, confidence]:
        how estimator systems keep an estimate in discrete state (cheap to copy, unlike an
        abstract value, which Drake deep-copies on every unrestricted update)."""
        return np.array(
            [
                -1.0 if self.link is None else float(self.link),
                self.distance,
                *self.point,
                *self.force,
                self.residual,
                float(self.determinate),
                self.confidence,
            ]
        )

    @classmethod
    def from_vector(cls, x: ArrayLike) -> ContactEstimate:
        x = np.asarray(x, dtype=float)
        link = None if x[0] < 0 else int(x[0])
        return cls(link, float(x[1]), x[2:4].copy(), x[4:6].copy(), float(x[6]), bool(x[7] > 0.5), float(x[8]))

    @classmethod
    def indeterminate(cls, link: int | None = None, residual: float = float("nan")) -> ContactEstimate:
        """An estimate that places no contact."""
        nan2 = np.full(2, np.nan)
        return cls(link, float("nan"), nan2, nan2.copy(), float(residual), False)

"""What makes a Meshcat recording readable: a camera framed on the task, and shapes for what the
plant does not draw (the simulated person's hands).

`frame_camera` points Meshcat's camera at a task (it is saved in `StaticHtml`). `PersonHandsVisual`
draws the two hands of `HumanPartner` as simple shapes at its grasp points on the box, each a palm
(a box 8.5 x 2 x 19 cm: adult hand breadth and length, ANSUR II 50th percentile, rounded) with a
forearm (a cylinder 7 cm across, 25 cm long) reaching away from the far face, following the box.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Box, Cylinder, Meshcat, Rgba
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem

from contactkit.common.validation import as_matrix, as_scalar

SKIN = Rgba(0.87, 0.68, 0.55, 1.0)
PALM = (0.085, 0.02, 0.19)  # m: breadth, thickness, length
FOREARM_RADIUS, FOREARM_LENGTH = 0.035, 0.25  # m


def frame_camera(meshcat: Meshcat, target_W, distance: float, direction=(0.0, -0.25, 1.0)) -> None:
    """Puts the camera `distance` (m) from `target_W` along `direction` (world; default from
    above, slightly in front), looking at the target."""
    target = np.asarray(target_W, dtype=float)
    d = np.asarray(direction, dtype=float)
    as_scalar(distance, "distance", low=0.0, low_inclusive=False)
    meshcat.SetCameraPose(target + distance * d / np.linalg.norm(d), target)  # pyright: ignore[reportArgumentType]


class PersonHandsVisual(LeafSystem):
    """Draws the person's hands at their grasp points on the box, `rate` times a second (also into
    an active Meshcat recording, at the context time).

    .. pydrake_system::

        name: PersonHandsVisual
        input_ports:
        - body_poses
        output_ports: []

    Args:
        meshcat: where to draw.
        box_body_index: the plant BodyIndex of the box.
        hand_points_B: (2, 3) the grasp points in the box frame B (m), on the face whose outward
            normal is -z_B.
        rate: drawing rate (Hz), the recording's.
    """

    def __init__(self, meshcat: Meshcat, box_body_index, hand_points_B, rate: float = 25.0):
        super().__init__()
        self._meshcat = meshcat
        self._box = int(box_body_index)
        self._hands = as_matrix(hand_points_B, "hand_points_B", 2, 3)
        self._poses = self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        self.DeclarePeriodicPublishEvent(1.0 / as_scalar(rate, "rate", low=0.0, low_inclusive=False), 0.0, self._draw)
        # Each hand's shapes in the hand frame G (at the grasp point, axes as B's): the palm flat
        # on the face (its length along y_B, up), the forearm from its heel straight away along -z_B.
        self._parts = {
            "palm": (Box(PALM[0], PALM[2], PALM[1]), RigidTransform([0.0, 0.0, -PALM[1] / 2])),  # pyright: ignore[reportArgumentType, reportCallIssue]
            "forearm": (
                Cylinder(FOREARM_RADIUS, FOREARM_LENGTH),
                RigidTransform([0.0, -PALM[2] / 4, -PALM[1] - FOREARM_LENGTH / 2]),  # pyright: ignore[reportArgumentType, reportCallIssue]
            ),
        }
        for i in range(2):
            for name, (shape, _) in self._parts.items():
                meshcat.SetObject(f"person/hand_{i}/{name}", shape, SKIN)

    def body_poses_input(self):
        return self._poses

    def _draw(self, context):
        X_WB = self._poses.Eval(context)[self._box]  # pyright: ignore[reportIndexIssue]
        t = context.get_time()
        for i, p_B in enumerate(self._hands):
            X_WG = X_WB @ RigidTransform(p_B)
            for name, (_, X_GS) in self._parts.items():
                self._meshcat.SetTransform(f"person/hand_{i}/{name}", X_WG @ X_GS, t)

"""A Meshcat recording of a replayed log: the chain posed from the log, the estimate drawn on it.

The model is drawn as the estimators read it (`make_chain_plant`: a free base welded at the world
origin); every frame sets the joints from the log and draws
the estimated contact point (red sphere) and the force on the chain (red arrow, `FORCE_SCALE`
metres per newton), and, where the log carries the truth (`true_x`, `true_y` in B), the true contact
point (green sphere). The camera looks down the joint axis at the chain (`frame_camera`). Saved as one
self-contained HTML file, atomically.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Cylinder, Meshcat, MeshcatVisualizer, Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder

from contactkit.common.files import write_text_atomic
from contactkit.common.joint_log import JointLog
from contactkit.estimators.chain import make_chain_plant
from contactkit.systems.meshcat_views import frame_camera

FORCE_SCALE = 0.01  # m of arrow per N
MAX_ARROW = 0.08  # m: longer forces are drawn at this length
FRAMES_PER_SECOND = 30.0
ESTIMATE_COLOUR = Rgba(0.85, 0.1, 0.1, 1.0)
TRUTH_COLOUR = Rgba(0.1, 0.7, 0.2, 1.0)


def _arrow_pose(origin_W: np.ndarray, force_W: np.ndarray) -> tuple[RigidTransform, float]:
    """Pose of a z-axis cylinder from `origin_W` along `force_W`, and its length (m)."""
    magnitude = float(np.linalg.norm(force_W))
    length = min(FORCE_SCALE * magnitude, MAX_ARROW)
    z = force_W / magnitude if magnitude > 0 else np.array([0.0, 0.0, 1.0])
    R = RotationMatrix.MakeFromOneVector(z, 2)  # pyright: ignore[reportArgumentType]
    # The arrow ends at the contact, pointing into the chain as the force does.
    return RigidTransform(R, origin_W - 0.5 * length * z), length  # pyright: ignore[reportArgumentType, reportCallIssue]


def write_estimate_recording(path, model: str, chain, log: JointLog, table: dict):
    """Writes the recording of `log` with the estimates `table` (the OUT.csv columns) to `path`;
    `chain` is the `CompliantChain` of `model` the estimates refer to."""
    plant, scene_graph = make_chain_plant(model, log.joint_names[0])
    builder = DiagramBuilder()
    builder.AddSystem(plant)
    builder.AddSystem(scene_graph)
    builder.Connect(plant.get_geometry_pose_output_port(), scene_graph.get_source_pose_port(plant.get_source_id()))  # pyright: ignore[reportArgumentType]
    builder.Connect(scene_graph.get_query_output_port(), plant.get_geometry_query_input_port())
    meshcat = Meshcat()
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    X_WB = plant.EvalBodyPoseInWorld(plant_context, plant.GetBodyByName(chain.base_name)) @ chain.X_PB
    joints = [plant.GetJointByName(name) for name in log.joint_names]

    meshcat.SetObject("estimate/point", Sphere(0.003), ESTIMATE_COLOUR)
    meshcat.SetObject("estimate/force", Cylinder(0.0015, 1.0), ESTIMATE_COLOUR)
    has_truth = {"true_x", "true_y"} <= set(log.truth)
    if has_truth:
        meshcat.SetObject("truth/point", Sphere(0.003), TRUTH_COLOUR)
    reach = float(np.sum(chain.link_lengths))
    frame_camera(meshcat, X_WB @ np.array([0.5 * reach, 0.0, 0.0]), 0.8 * reach)

    step = max(1, int(round(log.mean_rate / FRAMES_PER_SECOND)))
    visualizer.StartRecording(False)
    for k in range(0, log.num_samples, step):
        t = float(log.t[k] - log.t[0])
        context.SetTime(t)
        for joint, value in zip(joints, log.q[k]):
            joint.set_angle(plant_context, value)  # pyright: ignore[reportAttributeAccessIssue]
        diagram.ForcedPublish(context)
        visible = bool(table["determinate"][k])
        meshcat.SetProperty("estimate", "visible", visible, t)
        if visible:
            point_W = X_WB @ np.array([table["x"][k], table["y"][k], 0.0])
            force_W = X_WB.rotation() @ np.array([table["fx"][k], table["fy"][k], 0.0])
            meshcat.SetTransform("estimate/point", RigidTransform(point_W), t)
            X_arrow, length = _arrow_pose(point_W, force_W)
            meshcat.SetTransform("estimate/force", X_arrow, t)
            meshcat.SetProperty("estimate/force", "scale", [1.0, 1.0, max(length, 1e-4)], t)
        if has_truth:
            x, y = log.truth["true_x"][k], log.truth["true_y"][k]
            meshcat.SetProperty("truth", "visible", bool(np.isfinite(x)), t)
            if np.isfinite(x):
                meshcat.SetTransform("truth/point", RigidTransform(X_WB @ np.array([x, y, 0.0])), t)
    visualizer.StopRecording()
    visualizer.PublishRecording()
    return write_text_atomic(path, meshcat.StaticHtml())

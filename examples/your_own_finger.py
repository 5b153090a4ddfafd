"""Your own finger: every contactkit contact estimator on a three-joint finger that is not the paper's.

The finger is models/urdf/three_joint_finger.sdf (the Allegro Hand's index-finger geometry on
spring-loaded joints; every number is sourced in the file). It stands on a fixed mount and a 1 cm
pole on an x-y stage pushes it (experiments/scenarios/three_joint_finger_station.yaml). Nothing
about the finger is typed in this script: the chain (joint order, link lengths, collision
outlines, stiffness, rest posture) is read from the station's plant, and every estimator is built
from that one description. The empirical estimator needs examples: the script makes a small
training set first, pushing the same station at a few known places with other noise seeds.

    python examples/your_own_finger.py                          # push the medial phalanx
    python examples/your_own_finger.py --link 2 --distance 0.03 --out your_own_finger.html

It prints each estimator's last estimate against the truth and saves the run as a self-contained
Meshcat HTML file (the estimates drawn as coloured dots).
"""

import argparse
import dataclasses

import numpy as np
from pydrake.geometry import Meshcat, Rgba, Sphere
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.trajectories import PiecewisePolynomial

from contactkit.common.files import write_text_atomic
from contactkit.common.random import derived_seed, rng_for
from contactkit.estimators.chain import CompliantChain
from contactkit.estimators.empirical import EmpiricalContactEstimator, NearestMeanContactClassifier
from contactkit.estimators.model_based import ModelBasedEstimator
from contactkit.estimators.spc import SpcEstimator
from contactkit.estimators.stiffness_chain import StiffnessChainEstimator
from contactkit.systems.chain_station import STATION_SCENARIOS, MakeCompliantChainStation, load_chain_station_scenario

SCENARIO = STATION_SCENARIOS / "three_joint_finger_station.yaml"
PUSHER = "pusher"
# The pole's path along a phalanx's outward normal (the back of the finger), from its centre line:
# it starts clear of every outline (phalanx half-thickness 9.8 mm, tip radius 12 mm, pole 10 mm) and
# ends 12 mm from the centre line, 8-10 mm past the surface, at 2 cm/s (quasi-static). Ours.
START_OFFSET, END_OFFSET, SPEED = 0.035, 0.012, 0.02
COLOURS = {
    "closed_form": Rgba(0.9, 0.2, 0.2, 1),
    "spc": Rgba(0.2, 0.6, 0.9, 1),
    "empirical": Rgba(0.9, 0.7, 0.1, 1),
    "model_based": Rgba(0.2, 0.8, 0.3, 1),
}


@dataclasses.dataclass(frozen=True)
class Push:
    """Where the pole aims: link index, distance along it from its joint (m), a jitter along the
    link (m); with `touches` false the pole stays where it starts, clear of the finger."""

    link: int
    distance: float
    jitter: float = 0.0
    touches: bool = True


@dataclasses.dataclass(frozen=True)
class PushResult:
    """The truth at the end of a push and each estimator's last estimate (ContactEstimate)."""

    push: Push
    true_link: int
    true_distance: float
    true_offset: float
    true_point_B: np.ndarray
    displacement: np.ndarray
    estimates: dict


def add_estimators(builder, station, chain: CompliantChain, rate: float, names, empirical=None) -> dict:
    """Adds the named estimators, each built from `chain` alone, wired to the station's encoders
    (and, for those that use it, its hand pose). `empirical` is the training set of
    `make_training_set`. Returns {name: system}."""
    systems = {}
    for name in names:
        if name == "closed_form":  # paper 000, Section V
            system = StiffnessChainEstimator.from_chain(chain, rate)
        elif name == "spc":  # Section VI
            system = SpcEstimator.from_chain(chain, rate)
        elif name == "model_based":  # ours (estimators/model_based.py)
            system = ModelBasedEstimator.from_chain(chain, rate)
        elif name == "empirical":  # Section VII, with the paper's best metric (Section IX)
            if empirical is None:
                raise ValueError("empirical: the empirical estimator needs a training set")
            X, y, points = empirical
            classifier = NearestMeanContactClassifier("cosine").fit(X, y)
            system = EmpiricalContactEstimator.from_chain(chain, classifier, rate, points)
        else:
            raise ValueError(f"names: unknown estimator {name!r}, expected some of {sorted(COLOURS)}")
        systems[name] = builder.AddNamedSystem(name, system)
        builder.Connect(station.GetOutputPort("joint_positions_measured"), system.joint_positions_measured_input())
        if name in ("spc", "model_based"):
            builder.Connect(station.GetOutputPort("hand_pose_measured"), system.hand_pose_measured_input())
    return systems


class FingerPushRig:
    """The station, the chain read from it and the estimators in one Diagram, re-run per push.

    Args:
        estimators: which estimators to add (some of COLOURS' keys).
        empirical: the training set of "empirical", see `add_estimators`.
        meshcat: optional, for a recording.
    """

    def __init__(self, estimators=("closed_form", "model_based"), empirical=None, meshcat=None):
        self.scenario = load_chain_station_scenario(SCENARIO)
        builder = DiagramBuilder()
        self.station = builder.AddNamedSystem("station", MakeCompliantChainStation(self.scenario, meshcat))
        plant = self.station.GetSubsystemByName("plant")
        scene_graph = self.station.GetSubsystemByName("scene_graph")
        self.chain = CompliantChain.from_plant(plant, scene_graph, self.scenario.joints)
        rate = self.scenario.encoder.rate
        self.estimators = add_estimators(builder, self.station, self.chain, rate, estimators, empirical)
        self.diagram = builder.Build()
        self.meshcat = meshcat
        self._plant = plant
        context = plant.CreateDefaultContext()
        base = plant.GetFrameByName(self.chain.base_name, plant.GetModelInstanceByName(self.scenario.hand))
        self.X_WB = base.CalcPoseInWorld(context) @ self.chain.X_PB
        self._X_WS = plant.GetFrameByName("stage", plant.GetModelInstanceByName(PUSHER)).CalcPoseInWorld(context)
        self._path_source = self.station.GetSubsystemByName(f"{PUSHER}_path")

    def pole_path(self, push: Push) -> tuple[np.ndarray, np.ndarray]:
        """(times (s), stage positions (k, 2) m) of a push normal to the link at rest."""
        q = self.chain.rest_posture
        p_B = self.chain.point_on_link(q, push.link, push.distance)
        angle = self.chain.link_poses(q)[1][push.link]
        along, normal = np.array([np.cos(angle), np.sin(angle)]), np.array([np.sin(angle), -np.cos(angle)])
        end_offset = END_OFFSET if push.touches else START_OFFSET
        ends = [p_B + push.jitter * along + offset * normal for offset in (START_OFFSET, end_offset)]
        stage = [(self._X_WS.inverse() @ self.X_WB @ np.r_[p, 0.0])[:2] for p in ends]
        travel = (START_OFFSET - END_OFFSET) / SPEED
        times = np.array([0.0, 0.1, 0.1 + travel, 0.6 + travel])
        return times, np.array([stage[0], stage[0], stage[1], stage[1]])

    def run(self, push: Push, encoder_seed: int = 0, record: bool = False) -> PushResult:
        """Pushes the finger from rest at time 0 and returns truth and estimates at the end."""
        times, positions = self.pole_path(push)
        self._path_source.UpdateTrajectory(PiecewisePolynomial.FirstOrderHold(times, positions.T))
        context = self.diagram.CreateDefaultContext()
        plant_context = self._plant.GetMyMutableContextFromRoot(context)
        self._plant.SetPositions(plant_context, self._plant.GetModelInstanceByName(PUSHER), positions[0])
        encoder = self.station.GetSubsystemByName("joint_encoder")
        encoder.SetNoiseSeed(encoder.GetMyMutableContextFromRoot(context), encoder_seed)
        simulator = Simulator(self.diagram, context)
        if record and self.meshcat is not None:
            self.meshcat.StartRecording()
        simulator.AdvanceTo(times[-1])
        if record and self.meshcat is not None:
            self.meshcat.StopRecording()
            self.meshcat.PublishRecording()
        return self._result(push, context)

    def _result(self, push: Push, context) -> PushResult:
        station_context = self.station.GetMyContextFromRoot(context)
        q_true = self.station.GetOutputPort("finger_state_true").Eval(station_context)[: self.chain.num_joints]
        q_measured = self.station.GetOutputPort("joint_positions_measured").Eval(station_context)
        contact = self.station.GetOutputPort("contact_ground_truth").Eval(station_context).dominant()
        if contact is None or contact.body not in self.chain.link_names:
            link, distance, offset, point_B = -1, float("nan"), float("nan"), np.full(2, np.nan)
        else:
            link = self.chain.link_names.index(contact.body)
            point_B = (self.X_WB.inverse() @ contact.point_W)[:2]
            distance, offset = self.chain.link_coordinates(q_true, link, point_B)
        estimates = {
            name: system.contact_estimate_output().Eval(system.GetMyContextFromRoot(context))
            for name, system in self.estimators.items()
        }
        displacement = self.chain.planar_displacement(q_measured, self.chain.rest_posture)
        return PushResult(push, link, distance, offset, point_B, displacement, estimates)

    def draw_estimates(self, result: PushResult) -> None:
        """Coloured dots in Meshcat at each determinate estimate's point."""
        if self.meshcat is None:
            return
        for name, estimate in result.estimates.items():
            if estimate.determinate:
                self.meshcat.SetObject(f"estimates/{name}", Sphere(0.003), COLOURS[name])
                self.meshcat.SetTransform(f"estimates/{name}", RigidTransform(self.X_WB @ np.r_[estimate.point, 0.003]))


# The empirical estimator's training places (link, distance along it from its joint, m): two per
# phalanx, away from the joints; location 0 is no contact. Ours, as paper 000 chose its ten.
TRAINING_LOCATIONS = {1: (0, 0.02), 2: (0, 0.04), 3: (1, 0.012), 4: (1, 0.028), 5: (2, 0.012), 6: (2, 0.03)}


def make_training_set(trials: int = 3, seed: int = 0, locations=None):
    """A training set for the empirical estimator, made with the station: `trials` pushes aimed at
    each location with other encoder seeds and a 2 mm (1σ) jitter along the link, and `trials`
    samples at rest (location 0), all drawn from `seed`.

    Returns (displacements (n, joints) rad, location labels (n,), location points): each
    location's point is where its pushes touched on average (link, distance along it, offset from
    its axis, m; from the ground truth, as paper 000 measured its locations), which the estimator
    reports for that location.
    """
    locations = TRAINING_LOCATIONS if locations is None else locations
    rig = FingerPushRig(estimators=())
    X, y, touched = [], [], {}
    for number, (link, distance) in [(0, (0, 0.02)), *locations.items()]:
        for trial in range(trials):
            jitter = 0.002 * rng_for(seed, "training", number, trial).standard_normal()
            result = rig.run(
                Push(link, distance, jitter, touches=number != 0), derived_seed(seed, "encoder", number, trial)
            )
            X.append(result.displacement)
            y.append(number)
            if number != 0:
                if result.true_link != link:
                    raise RuntimeError(f"training push {number}.{trial} touched link {result.true_link}, not {link}")
                touched.setdefault(number, []).append((result.true_distance, result.true_offset))
    points = {number: (locations[number][0], *np.mean(touched[number], axis=0)) for number in touched}
    return np.array(X), np.array(y), points


def print_result(result: PushResult) -> None:
    """Each estimate against the truth: the link, the distance along it and the point's error."""
    p = result.push
    print(f"pole aimed at link {p.link}, {1000 * p.distance:.1f} mm from its joint")
    print(f"  truth        link {result.true_link}, {1000 * result.true_distance:.1f} mm")
    for name, e in result.estimates.items():
        if not e.determinate:
            print(f"  {name:<12} indeterminate")
            continue
        along = abs(e.distance - result.true_distance) if e.link == result.true_link else float("nan")
        point = np.linalg.norm(np.asarray(e.point) - result.true_point_B)
        print(
            f"  {name:<12} link {e.link}, {1000 * e.distance:.1f} mm   "
            f"(error {1000 * along:.1f} mm along the link, point {1000 * point:.1f} mm off)"
        )
    print(
        "  (the closed form's point lies on the link's centre line, as its line-chain model says;\n"
        "   SPC needs the hand to move against a still obstacle, Section VI: here the obstacle moves)"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--link", type=int, default=1, help="phalanx to push: 0 proximal, 1 medial, 2 distal")
    parser.add_argument("--distance", type=float, default=0.028, help="where along it, from its joint (m)")
    parser.add_argument("--trials", type=int, default=3, help="training pushes per location (empirical)")
    parser.add_argument("--out", default="your_own_finger.html")
    args = parser.parse_args()

    print(f"training the empirical estimator: {args.trials} pushes at each of {len(TRAINING_LOCATIONS)} places ...")
    training = make_training_set(args.trials)
    meshcat = Meshcat()
    rig = FingerPushRig(tuple(COLOURS), empirical=training, meshcat=meshcat)
    result = rig.run(Push(args.link, args.distance), encoder_seed=1, record=True)
    print_result(result)
    rig.draw_estimates(result)
    write_text_atomic(args.out, meshcat.StaticHtml())
    print(f"saved {args.out} (open it in any browser)")


if __name__ == "__main__":
    main()

"""Paper 000's closed-loop demos (Fig. 9): wall time per trial and of the whole demo suite.

Per trial: one obstacle-avoidance and one cup trial per estimator, in one demo Diagram each (built
once, as a worker does), the best of a few placements' runs being the least disturbed by other
processes on the shared cores; with the simulated time, for the real-time factor, and the process's
CPU time per trial, which other processes disturb less than the wall time. The suite:
`experiments.finger_demos.main` (stiffness identification, classifier training, 50 avoidance
placements per estimator plus the side-only variants, 20 cup placements per estimator, on 2 cores).
`--quick` skips the suite.
"""

import argparse
import os
import tempfile
import time

import numpy as np

from benchmarks.common import report
from contactkit.experiments.finger_demo_trials import (
    DemoTrialRunner,
    draw_placements,
    finger_knowledge,
    train_empirical_classifier,
)
from contactkit.experiments.sweep import SweepSettings
from contactkit.models import shadow_finger as sf
from contactkit.systems.contact_adapter import ESTIMATOR_KINDS
from contactkit.systems.finger_station import FingerStationScenario


def per_trial(figures, placements_per_demo: int = 3):
    scenario = FingerStationScenario()
    with tempfile.TemporaryDirectory() as folder:
        classifier = train_empirical_classifier(
            scenario, 0, folder, per_location=5, no_contact=5, settings=SweepSettings(progress=False)
        )
    knowledge = finger_knowledge(sf.STIFFNESS, classifier)
    for demo in ("obstacle_avoidance", "cup_localisation"):
        placements = draw_placements(demo, 0, placements_per_demo, knowledge.geometry)
        for kind in ESTIMATOR_KINDS:
            started = time.perf_counter()
            runner = DemoTrialRunner(demo, scenario, kind, knowledge)
            figures[f"{demo}_{kind}_build_s"] = time.perf_counter() - started
            outcomes, cpu = [], []
            for p in placements:
                cpu_started = time.process_time()
                outcomes.append(runner.run(p))
                cpu.append(time.process_time() - cpu_started)
            best = min(outcomes, key=lambda o: o["wall_time_s"])
            figures[f"{demo}_{kind}_cpu_s_per_trial"] = float(np.mean(cpu))
            figures[f"{demo}_{kind}_wall_s_per_trial"] = best["wall_time_s"]
            figures[f"{demo}_{kind}_real_time_factor"] = best["sim_time_s"] / best["wall_time_s"]
            figures[f"{demo}_{kind}_mean_wall_s_per_trial"] = float(np.mean([o["wall_time_s"] for o in outcomes]))


def suite(figures):
    from contactkit.experiments.finger_demos import main as demos

    with tempfile.TemporaryDirectory() as out:
        started = time.perf_counter()
        demos(["--out", out])
        figures["demo_suite_wall_time_s"] = time.perf_counter() - started


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true", help="skip the full demo suite")
    args, _ = parser.parse_known_args()  # `python -m benchmarks finger_demos --quick`
    figures = {"load_average_1min_at_start": os.getloadavg()[0]}
    per_trial(figures)
    if not args.quick:
        suite(figures)
    figures["load_average_1min_at_end"] = os.getloadavg()[0]
    report("finger_demos", figures)


if __name__ == "__main__":
    main()

"""What the pressure-field meshes cost: the plant's step from a held grasp, per resolution hint.

Run by hand: ``python benchmarks/bench_resolution.py [--experiment sphere_finger]
[--variants 4/5 4/8 6/5] [--rounds 3] [--seconds 2] [--trials]``.

Each variant is ``TIP/OBJECT``: the ``drake:mesh_resolution_hint`` (mm) of the five fingertips'
compliant geometry and of the object's rigid one (spheres and cylinders only: boxes and convex
meshes are used as they are). A variant's models are a temporary copy of ``models/`` with those
hints, so the shipped files stay untouched. The experiment's trial runs once with the shipped
models to the start of its hold phase; from that state, with the controllers' commands held
constant, each variant's bare plant (gravity feed-forward, no controllers) simulates
``--seconds``, the variants taking turns ``--rounds`` times so that the machine's load falls on
all alike. The table gives per variant the contact-surface faces at the end (one SAP constraint
each), the median real-time factor, the ratio to the first variant's, and how far the object
slid in the hand meanwhile (mm) against the first variant's. ``--trials`` also runs the whole
golden trial with each variant's models and prints its outcome and the largest differences
from the golden trace (``tests/golden``): the accuracy a coarser mesh costs.
"""

from __future__ import annotations

import argparse
import re
import shutil
import statistics
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from bench_trial import held_plant, held_state
from pydrake.systems.analysis import Simulator

from adagrasp_drake import paths
from adagrasp_drake.sim import golden

HINT = re.compile(r"<drake:mesh_resolution_hint>[^<]*</drake:mesh_resolution_hint>")


def parse_variant(text: str) -> tuple[float, float]:
    """``"4/5"`` -> (0.004, 0.005) m; ValueError naming the variant otherwise."""
    try:
        tip, obj = (float(part) for part in text.split("/"))
    except ValueError:
        raise ValueError(f"variant {text!r}: expected TIP/OBJECT in mm, e.g. 4/5") from None
    if not (0.5 <= tip <= 50 and 0.5 <= obj <= 50):
        raise ValueError(f"variant {text!r}: hints must be in [0.5, 50] mm")
    return tip / 1000.0, obj / 1000.0


def _set_hint(text: str, geometry: str, hint: float) -> str:
    """``text`` (an SDF) with the hint of the collision named ``geometry`` set to ``hint`` m."""
    start = text.index(f'<collision name="{geometry}"')
    end = text.index("</collision>", start)
    block = HINT.sub(f"<drake:mesh_resolution_hint>{hint:g}</drake:mesh_resolution_hint>",
                     text[start:end])
    return text[:start] + block + text[end:]


def write_models(folder: Path, object_name: str, tip: float, obj: float) -> Path:
    """A copy of the shipped models in ``folder`` with the variant's hints; its models dir."""
    target = folder / "models"
    shutil.copytree(paths.models_dir(), target)
    hand_sdf = target / "hand" / "hand.sdf"
    text = hand_sdf.read_text()
    for geometry in re.findall(r'<collision name="(\w+_fingertip_collision)"', text):
        text = _set_hint(text, geometry, tip)
    hand_sdf.write_text(text)
    object_sdf = target / "objects" / f"{object_name}.sdf"
    text = object_sdf.read_text()
    if HINT.search(text):
        object_sdf.write_text(HINT.sub(
            f"<drake:mesh_resolution_hint>{obj:g}</drake:mesh_resolution_hint>", text))
    return target


@contextmanager
def models_from(folder: Path):
    """Build scenes from ``folder`` instead of the shipped models while inside."""
    shipped = paths.models_dir
    paths.models_dir = lambda: folder
    try:
        yield
    finally:
        paths.models_dir = shipped


class BarePlant:
    """One variant's plant with constant commands, restarted from the held state each run."""

    def __init__(self, scenario, state, commands):
        self.diagram, self.scene = held_plant(scenario, commands)
        self.state = state

    def run(self, seconds: float) -> tuple[float, int, float]:
        """(real-time factor, contact-surface faces at the end, object slip in the palm mm)."""
        simulator = Simulator(self.diagram)
        plant = self.scene.plant
        context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
        plant.SetPositionsAndVelocities(context, self.state)
        palm = plant.GetBodyByName("palm")
        body = self.scene.object_body

        def in_palm():
            X_PO = palm.EvalPoseInWorld(context).inverse().multiply(
                body.EvalPoseInWorld(context))
            return X_PO.translation()

        start_pose = in_palm()
        simulator.Initialize()
        start = time.perf_counter()
        simulator.AdvanceTo(seconds)
        wall = time.perf_counter() - start
        results = plant.get_contact_results_output_port().Eval(context)
        faces = sum(results.hydroelastic_contact_info(i).contact_surface().num_faces()
                    for i in range(results.num_hydroelastic_contacts()))
        return seconds / wall, faces, 1000.0 * float(np.linalg.norm(in_palm() - start_pose))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiment", default="sphere_finger",
                        choices=sorted({name for name, _ in golden.TRIALS}))
    parser.add_argument("--strategy", default="adaptive")
    parser.add_argument("--variants", nargs="+", default=["4/5", "4/8", "4/10", "6/5"],
                        help="TIP/OBJECT resolution hints, mm; the first is the reference")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--trials", action="store_true",
                        help="also run the golden trial with each variant's models")
    args = parser.parse_args()
    if (args.experiment, args.strategy) not in golden.TRIALS:
        parser.error(f"{args.experiment}/{args.strategy} is not a golden trial")
    if args.rounds < 1 or not 0 < args.seconds <= 30:
        parser.error("--rounds must be >= 1 and --seconds in (0, 30]")
    try:
        variants = [parse_variant(v) for v in args.variants]
    except ValueError as error:
        parser.error(str(error))
    scenario = golden.scenario_for(args.experiment, args.strategy)
    state, commands = held_state(scenario)
    with tempfile.TemporaryDirectory() as tmp:
        folders = [write_models(Path(tmp) / f"v{k}", scenario.object, *v)
                   for k, v in enumerate(variants)]
        plants = []
        for folder in folders:
            with models_from(folder):
                plants.append(BarePlant(scenario, state, commands))
        runs = [[] for _ in variants]
        for _ in range(args.rounds):
            for k, plant in enumerate(plants):
                runs[k].append(plant.run(args.seconds))
        print(f"{args.experiment}/{args.strategy}, held from its hold phase, {args.seconds:g} s x "
              f"{args.rounds} rounds taken in turn")
        print(f"{'tip/object mm':<14} {'faces':>6} {'rtf':>6} {'x ref':>6} {'slip mm':>8}")
        reference = statistics.median(r[0] for r in runs[0])
        for text, run in zip(args.variants, runs):
            rtf = statistics.median(r[0] for r in run)
            print(f"{text:<14} {run[-1][1]:>6d} {rtf:>6.2f} {rtf / reference:>6.2f} "
                  f"{run[-1][2]:>8.3f}")
        if not args.trials:
            return
        gold = golden.load(Path(__file__).resolve().parents[1] / "tests" / "golden"
                           / golden.file_name(args.experiment, args.strategy))
        for text, folder in zip(args.variants, folders):
            with models_from(folder):
                start = time.perf_counter()
                result, trace = golden.run(args.experiment, args.strategy)
                wall = time.perf_counter() - start
            largest = golden.largest_differences(gold, trace)
            print(f"{text}: success {result.success} ({result.failure_reason}), "
                  f"{result.sim_time_s:.2f} s simulated in {wall:.1f} s; largest differences: "
                  + ", ".join(f"{name} {value:.3g} {golden.UNITS[name]}"
                              for name, (value, _, _) in largest.items()))


if __name__ == "__main__":
    main()

"""The ``adagrasp`` command line: run a ``grasp`` trial, a success-rate ``campaign`` and its
``report`` and ``replay`` one of its trials, write the ``diagram`` graph, rate a grasp's
``robust`` quality under pose uncertainty, ``show`` a scene, list ``objects``, print a ``plan``,
write the catalog's ``plans``, draw grasp-quality ``map``s, derive the ``compensation`` table.

Bad input (unknown object or field, out-of-range pose error, unreadable scenario) prints one line
``adagrasp: error: ...`` and exits with code 2, writing no file.
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
import time
from pathlib import Path

from typing import TYPE_CHECKING

from adagrasp_drake import objects

if TYPE_CHECKING:  # imported where used: `adagrasp --help` loads no Drake
    from adagrasp_drake.sim.scene import SceneConfig


class UsageError(ValueError):
    """Input the command cannot run with; reported with exit code 2."""


def load_scene_config(path: str | Path) -> SceneConfig:
    """A :class:`SceneConfig` from a YAML file; unknown keys and wrong types raise ValueError."""
    from pydrake.common.yaml import yaml_load_typed

    from adagrasp_drake.sim.scene import SceneConfig

    path = Path(path)
    if not path.is_file():
        raise UsageError(f"scenario file {str(path)!r} does not exist")
    try:
        return yaml_load_typed(schema=SceneConfig, filename=str(path))
    except RuntimeError as error:
        raise UsageError(f"scenario file {str(path)!r}: {error}") from None


def _override_object_and_error(config, args: argparse.Namespace) -> None:
    """Apply ``--object`` and the pose-error options given on the command line to ``config``."""
    if args.object is not None:
        config.object = args.object
    for name in ("dx_mm", "dy_mm", "dtheta_deg"):
        value = getattr(args, name)
        if value is not None:
            setattr(config.pose_error, name, value)


def _scene_config(args: argparse.Namespace) -> SceneConfig:
    from adagrasp_drake.sim.scene import SceneConfig

    config = load_scene_config(args.scenario) if args.scenario else SceneConfig()
    _override_object_and_error(config, args)
    if args.time_step is not None:
        config.plant.time_step = args.time_step
    config.validated()
    return config


def _check_output(path: str | None) -> None:
    if path is not None and not Path(path).resolve().parent.is_dir():
        raise UsageError(f"--html: folder {str(Path(path).resolve().parent)!r} does not exist")


def _cmd_show(args: argparse.Namespace) -> int:
    from adagrasp_drake.sim.show import show
    from adagrasp_drake.sim.visualization import start_meshcat

    config = _scene_config(args)
    _check_output(args.html)
    if not args.duration > 0:
        raise UsageError(f"--duration must be > 0 s, got {args.duration}")
    meshcat = None
    if args.meshcat or args.html:
        meshcat = start_meshcat(args.port)
        if args.meshcat:
            print(f"Meshcat: {meshcat.web_url()}", flush=True)
    result = show(config, duration=args.duration, meshcat=meshcat, html=args.html,
                  realtime_rate=1.0 if args.meshcat else 0.0)
    print(f"{config.object}: simulated {result.simulated_s:.2f} s in {result.wall_s:.2f} s "
          f"(real-time factor {result.real_time_factor:.2f}); object moved "
          f"{result.object_drift_m * 1000:.3f} mm")
    if result.replay is not None:
        print(f"replay: {result.replay}")
    if args.meshcat:
        _keep_meshcat_open()
    return 0


def _cmd_objects(args: argparse.Namespace) -> int:
    rows = [o.describe() for o in objects.catalog()]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(f"{'name':<24} {'shape':<9} {'dimensions (mm)':<34} {'mass kg':>8} "
          f"{'mu table':>9} {'mu tip':>7}")
    for row in rows:
        dims = ", ".join(f"{k} {v:g}" for k, v in row["dimensions_mm"].items())
        print(f"{row['name']:<24} {row['shape']:<9} {dims:<34} {row['mass_kg']:>8.3f} "
              f"{row['friction_table']:>9.2f} {row['friction_fingertip']:>7.2f}")
    return 0


def _cmd_plan(args: argparse.Namespace) -> int:
    from adagrasp_drake.grasp.planning import plan_grasp

    plan = plan_grasp(objects.get(args.object))
    rows = [{"finger": f.finger, "E_mm": (f.E * 1000).round(3).tolist(), "d": f.d.round(6).tolist(),
             "I_mm": (f.I * 1000).round(3).tolist(), "force_N": round(f.force, 4)}
            for f in plan.fingers]
    if args.json:
        X = plan.X_OP
        print(json.dumps({"object": plan.object_name, "approach": plan.approach, "dq": plan.dq,
                          "X_OP": X.GetAsMatrix4().round(9).tolist(), "fingers": rows}, indent=2))
        return 0
    p = plan.X_OP.translation() * 1000
    print(f"{plan.object_name}: {plan.approach} grasp, dQ {plan.dq:+.4f}; palm origin in O "
          f"({p[0]:.1f}, {p[1]:.1f}, {p[2]:.1f}) mm")
    print(f"{'finger':<7} {'E (mm, O)':<26} {'d':<24} {'F_g (N)':>7}")
    for row in rows:
        E = ", ".join(f"{v:.1f}" for v in row["E_mm"])
        d = ", ".join(f"{v:+.3f}" for v in row["d"])
        print(f"{row['finger']:<7} {E:<26} {d:<24} {row['force_N']:>7.2f}")
    return 0


def _cmd_plans(args: argparse.Namespace) -> int:
    from adagrasp_drake.files import write_atomically
    from adagrasp_drake.grasp.planning import load_plans, plans_yaml

    models = [objects.get(name) for name in args.objects or ()] or list(objects.catalog())
    if args.check:
        return _check_plans(models)
    out = Path(args.out)
    _check_writable("--out", out)
    plans = load_plans(out) if args.objects else {}  # --objects replaces only theirs
    failures = []
    for obj, plan, refusal in _plan_each(models):
        if refusal is None:
            plans[obj.name] = plan
        else:
            failures.append(f"{obj.name}: {refusal}")
    if failures:
        raise UsageError("no plan for " + "; ".join(failures) + f"; {out} not written")
    write_atomically({out: plans_yaml(list(plans.values()), f"adagrasp plans --out {out}")
                      .encode()})
    print(f"wrote {out}: {len(plans)} planned grasps")
    return 0


def _check_plans(models: list) -> int:
    """0 if the planner computes each shipped plan of ``models`` again (every number within
    ``PLAN_TOLERANCE``), else 1, naming on stderr the objects whose plan differs and how."""
    from adagrasp_drake.grasp.planning import (
        PLAN_TOLERANCE,
        PLANS_COMMAND,
        plan_difference,
        shipped_plans,
    )

    shipped, differ = shipped_plans(), []
    for obj, plan, refusal in _plan_each(models):
        old = shipped.get(obj.name)
        why = refusal or ("no shipped plan" if old is None else plan_difference(old, plan))
        if why:
            differ.append(f"{obj.name}: {why}")
    if differ:
        print(f"adagrasp: {len(differ)} of {len(models)} shipped plans differ from the planner's: "
              + "; ".join(differ) + f"; regenerate them with {PLANS_COMMAND}", file=sys.stderr)
        return 1
    print(f"{len(models)} planned again: each shipped plan is the planner's (every number "
          f"within {PLAN_TOLERANCE:g})")
    return 0


def _plan_each(models: list):
    """(object, its plan or None, the planner's refusal or None) for each of ``models`` in turn,
    the time each took printed on stderr (planning an object takes 1-25 s). Each plan is one the
    arm reaches at the default scenario's placement (:func:`default_reachability`)."""
    from adagrasp_drake.grasp.planning import plan_grasp
    from adagrasp_drake.sim.diagram import default_reachability

    for obj in models:
        start = time.perf_counter()
        try:
            plan, refusal = plan_grasp(obj, palm_reachable=default_reachability(obj.name)), None
        except ValueError as error:
            plan, refusal = None, str(error)
        print(f"  {obj.name:<24} {time.perf_counter() - start:5.1f} s", file=sys.stderr,
              flush=True)
        yield obj, plan, refusal


def _finite(name: str, value: float, low: float, high: float, unit: str) -> float:
    """``value`` if it is finite and within (low, high], else a UsageError naming ``name``."""
    if not (math.isfinite(value) and low < value <= high):
        raise UsageError(f"{name} = {value:g} must be a finite number in "
                         f"({low:g}, {high:g}] {unit}")
    return value


def _cmd_map(args: argparse.Namespace) -> int:
    from adagrasp_drake.grasp import maps
    from adagrasp_drake.objects.pose import MAX_SHIFT

    range_mm = _finite("--range-mm", args.range_mm, 0.0, MAX_SHIFT * 1000.0, "mm")
    step_mm = _finite("--step-mm", args.step_mm, 0.0, range_mm, "mm (at most --range-mm)")
    theta_step = _finite("--theta-step-deg", args.theta_step_deg, 0.0, 90.0, "deg")
    per_side = 2 * math.floor(range_mm / step_mm + 1e-9) + 1
    if per_side > maps.MAX_SQUARES_PER_SIDE:
        raise UsageError(f"--step-mm = {step_mm:g} gives {per_side} squares per side for "
                         f"--range-mm {range_mm:g}; at most "
                         f"{maps.MAX_SQUARES_PER_SIDE} are allowed")
    obj = objects.get(args.object)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out: {str(out)!r} exists and is not a folder")
    start = time.perf_counter()
    paths = maps.write_maps(obj, out, range_m=range_mm / 1000.0, step_m=step_mm / 1000.0,
                            theta_step_deg=theta_step)
    print(f"{obj.name}: wrote {len(paths)} files to {out} in {time.perf_counter() - start:.1f} s")
    for path in paths:
        print(f"  {path}")
    return 0


def _cmd_compensation(args: argparse.Namespace) -> int:
    from adagrasp_drake.grasp.compensation import write_compensation_table
    from adagrasp_drake.grasp.thresholds import compensation_table

    out = Path(args.out)
    if not out.resolve().parent.is_dir():
        raise UsageError(f"--out: folder {str(out.resolve().parent)!r} does not exist")
    names = args.objects or None
    if names:
        for name in names:
            objects.get(name)
    command = f"adagrasp compensation --out {args.out}"
    if names:
        command += " --objects " + " ".join(names)
    table = compensation_table(
        names, progress=lambda name: print(f"  {name}", file=sys.stderr, flush=True))
    write_compensation_table(table, out, command=command)
    print(f"wrote {out}: {len(table.objects)} objects, {len(table.failures)} failed to plan")
    for rule in table.objects:
        theta = "" if rule.theta_eps_deg is None else f", theta_eps {rule.theta_eps_deg:g} deg"
        print(f"  {rule.object:<24} eps1 {rule.eps1_mm:6.2f} mm, "
              f"eps2 {rule.eps2_mm:6.2f} mm{theta}")
    for failure in table.failures:
        print(f"  {failure.object:<24} no plan: {failure.reason}")
    return 0


def _check_writable(option: str, path: Path) -> None:
    """A UsageError unless ``path`` can be written as a file: its folder exists, it is no folder."""
    if path.is_dir():
        raise UsageError(f"{option}: {str(path)!r} is a folder; give a file name")
    if not path.resolve().parent.is_dir():
        raise UsageError(f"{option}: folder {str(path.resolve().parent)!r} does not exist")


def _grasp_scenario(args: argparse.Namespace):
    from adagrasp_drake.sim.scenario import Scenario, load_scenario

    scenario = load_scenario(args.scenario) if args.scenario else Scenario()
    _override_object_and_error(scenario, args)
    if args.strategy is not None:
        scenario.strategy = args.strategy
    if args.seed is not None:
        scenario.seed = args.seed
    return scenario.validate()


def _summary(result) -> str:
    e, t = result.estimated_error, result.true_error
    lines = [f"{result.object}, {result.strategy}: "
             + ("SUCCESS" if result.success else f"FAILED ({result.failure_reason})"),
             f"  true error      dx {t['dx_mm']:+.1f} mm, dy {t['dy_mm']:+.1f} mm, "
             f"dtheta {t['dtheta_deg']:+.1f} deg"]
    if e is not None:
        fmt = lambda v, unit: "n/a" if v is None else f"{v:+.1f} {unit}"  # noqa: E731
        lines.append(f"  estimated error dx {fmt(e['dx_mm'], 'mm')}, dy {fmt(e['dy_mm'], 'mm')}, "
                     f"dtheta {fmt(e['dtheta_deg'], 'deg')}")
    dq = "n/a" if result.final_dq is None else f"{result.final_dq:+.4f}"
    lines += [f"  compensation {result.compensation}; lift {result.object_lift_mm:.1f} mm; "
              f"final dQ {dq}; fingers {', '.join(result.fingers_in_contact) or 'none'}",
              f"  pre-grasp pushed the object {result.pregrasp_object_shift_mm:.2f} mm; palm "
              f"contact {'yes' if result.palm_contact else 'no'}",
              "  phases " + ", ".join(f"{p['name']} {p['start']:.2f}-{p['end']:.2f}"
                                      for p in result.phases),
              f"  simulated {result.sim_time_s:.2f} s in {result.wall_time_s:.1f} s "
              f"(real-time factor {result.real_time_factor:.2f})"]
    return "\n".join(lines)


def _run_shown_trial(scenario, args: argparse.Namespace, title: str):
    """Simulate ``scenario`` with the view, plot and output options of ``grasp`` and
    ``replay`` (``--html``, ``--meshcat``, ``--port``, ``--plot``, ``--json``); its result."""
    from adagrasp_drake.sim.trial import run_trial
    from adagrasp_drake.sim.visualization import start_meshcat

    for option in ("html", "plot"):
        path = getattr(args, option)
        if path is not None:
            _check_writable(f"--{option}", Path(path))
    meshcat = None
    if args.meshcat or args.html:
        meshcat = start_meshcat(args.port)
        if args.meshcat:
            print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr, flush=True)
    result, log = run_trial(scenario, meshcat=meshcat, html=args.html, realtime=args.meshcat)
    if args.plot:
        from adagrasp_drake.sim.plotting import write_trial_plot

        write_trial_plot(log, args.plot, title=title)
    print(json.dumps(result.to_json(), indent=2) if args.json else _summary(result), flush=True)
    return result


def _cmd_grasp(args: argparse.Namespace) -> int:
    scenario = _grasp_scenario(args)
    _run_shown_trial(scenario, args, f"{scenario.object}, {scenario.strategy}")
    if args.meshcat:
        _keep_meshcat_open()
    return 0


def _keep_meshcat_open() -> None:
    """Block until Ctrl-C so the browser keeps its live view."""
    print("Meshcat stays open; press Ctrl-C to quit.", file=sys.stderr, flush=True)
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        pass


def _cmd_robust(args: argparse.Namespace) -> int:
    from adagrasp_drake.grasp.robust import ErrorDistribution, robust_quality

    obj = objects.get(args.object)
    distribution = ErrorDistribution(args.distribution, args.shift_mm, args.angle_deg)
    result = robust_quality(obj, distribution, samples=args.samples, seed=args.seed)
    if args.json:
        print(json.dumps(result.to_json(), indent=2, allow_nan=False))
        return 0
    d = result.distribution
    print(f"{obj.name}: {result.samples} pose errors, {d.kind} {d.shift_mm:g} mm"
          + (f", {d.angle_deg:g} deg" if d.angle_deg else "") + f", seed {result.seed}")
    print(f"{'grasp':<12} {'P(force closure)':>16} {'95 % interval':>16} {'interference':>12} "
          f"{'mean dQ':>9} {'wall s':>7}")
    for mode in (result.direct, result.compensated):
        low, high = mode.p_fc_interval
        mean = f"{mode.mean_dq_finite:+.3f}" if math.isfinite(mode.mean_dq_finite) else "n/a"
        print(f"{mode.mode:<12} {mode.p_fc:>16.3f} {f'[{low:.3f}, {high:.3f}]':>16} "
              f"{mode.out_fraction:>12.3f} {mean:>9} {mode.wall_time_s:>7.1f}")
    return 0


def _cmd_campaign(args: argparse.Namespace) -> int:
    from adagrasp_drake.campaign.plan import load_campaign
    from adagrasp_drake.campaign.execution import run_campaign

    config = load_campaign(args.config)
    store = Path(args.store or f"{Path(args.config).stem}.sqlite")
    _check_writable("--store", store)
    run = run_campaign(config, store, backend=args.backend, workers=args.workers,
                       scheduler=args.scheduler, progress=not args.no_progress,
                       retry_unfinished=args.retry_unfinished,
                       allow_identity_change=args.allow_identity_change,
                       command=shlex.join(["adagrasp", *args.argv]))
    print(f"{store}: {run.planned} trials planned, {run.already_stored} already stored, "
          f"{run.ran} run now in {run.wall_time_s:.0f} s ({run.successes} successes, "
          f"{run.unfinished} did not finish)")
    print(f"report: adagrasp report {store}")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from adagrasp_drake.campaign.plan import config_from_json
    from adagrasp_drake.campaign.report import markdown, summarize, write_report
    from adagrasp_drake.campaign.store import ResultsStore

    with ResultsStore(args.store) as store:
        rows = store.rows()
        runs = store.runs()
        config = config_from_json(store.config_text) if store.config_text else None
    if not rows:
        raise UsageError(f"results store {args.store!r} holds no trials yet")
    out = Path(args.out) if args.out else Path(args.store).resolve().parent
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out: {str(out)!r} exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    summary = summarize(rows, config, runs=runs, store=args.store)
    paths = write_report(summary, out, Path(args.store).stem)
    print(markdown(summary))
    print("wrote " + ", ".join(str(path) for path in paths))
    return 0


def _cmd_replay(args: argparse.Namespace) -> int:
    from adagrasp_drake.campaign.replay import identity_changes, reproduces, stored_trial

    row, scenario = stored_trial(args.store, args.key)
    result = _run_shown_trial(scenario, args, f"{row.key}, replayed").to_json()
    for line in identity_changes(row, result):
        print(f"  since it was stored: {line}", file=sys.stderr)
    differences = reproduces(row, result)
    for line in differences:
        print(f"  differs: {line}", file=sys.stderr)
    print(f"{row.key}: " + ("reproduced (outcome, failure reason, final dQ)" if not differences
                            else "did NOT reproduce"), file=sys.stderr, flush=True)
    if args.meshcat:
        _keep_meshcat_open()
    return 0 if not differences else 1


def _cmd_diagram(args: argparse.Namespace) -> int:
    from adagrasp_drake.sim.diagram import write_graph

    out = Path(args.out)
    _check_writable("--out", out)
    write_graph(out)
    print(f"wrote {out}")
    return 0


def _add_object_options(parser: argparse.ArgumentParser, error: str) -> None:
    """``--object`` and the pose-error options (``error`` names them in the help)."""
    parser.add_argument("--object", help="object name (see `adagrasp objects`)")
    parser.add_argument("--dx-mm", dest="dx_mm", type=float, help=f"{error} along x, mm")
    parser.add_argument("--dy-mm", dest="dy_mm", type=float, help=f"{error} along y, mm")
    parser.add_argument("--dtheta-deg", dest="dtheta_deg", type=float,
                        help=f"{error} about the object's z axis, degrees")


def _add_view_options(parser: argparse.ArgumentParser) -> None:
    """``--html``, ``--meshcat`` and ``--port``."""
    parser.add_argument("--html", help="write a self-contained Meshcat replay here")
    parser.add_argument("--meshcat", action="store_true",
                        help="live view on localhost (prints the URL), paced at real time")
    parser.add_argument("--port", type=int, help="Meshcat port (default: first free from 7000)")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="adagrasp", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)

    trial = commands.add_parser("grasp", help="simulate one grasp trial and judge it")
    trial.add_argument("scenario", nargs="?",
                       help="a Scenario YAML file (see diagrams/grasp_*.yaml)")
    _add_object_options(trial, "true pose error")
    trial.add_argument("--strategy", help="impedance, force_coordination or adaptive")
    trial.add_argument("--seed", type=int, help="seed of the sensor noise")
    _add_view_options(trial)
    trial.add_argument("--plot", help="write the fingertip/force/state-function figure (PNG)")
    trial.add_argument("--json", action="store_true", help="print the result as one JSON object")
    trial.set_defaults(run=_cmd_grasp)

    robust = commands.add_parser(
        "robust", help="probability of force closure under a pose-error distribution "
        "(kinematic Monte Carlo, direct and finger-compensated)")
    robust.add_argument("--object", required=True, help="object name (see `adagrasp objects`)")
    robust.add_argument("--distribution", default="uniform", help="uniform or gaussian")
    robust.add_argument("--shift-mm", dest="shift_mm", type=float, default=10.0,
                        help="uniform: half-width of the dx, dy box; gaussian: their sigma, mm")
    robust.add_argument("--angle-deg", dest="angle_deg", type=float, default=0.0,
                        help="the same for dtheta, degrees (0 for rotating bodies)")
    robust.add_argument("--samples", type=int, default=2000, help="Monte Carlo samples")
    robust.add_argument("--seed", type=int, default=0, help="seed of the samples")
    robust.add_argument("--json", action="store_true", help="print JSON")
    robust.set_defaults(run=_cmd_robust)

    campaign = commands.add_parser(
        "campaign", help="run a success-rate campaign into a results store (resumable)")
    campaign.add_argument("config", help="a campaign YAML file (see diagrams/campaign_*.yaml)")
    campaign.add_argument("--store", help="SQLite results store (default: CONFIG's name "
                          "with .sqlite, here); an existing one is resumed")
    campaign.add_argument("--workers", type=int,
                          help="trials at once on this machine (default: its cores)")
    campaign.add_argument("--backend", default="local", help="local (default) or dask")
    campaign.add_argument("--scheduler", help="the Dask scheduler, tcp://HOST:PORT")
    campaign.add_argument("--retry-unfinished", action="store_true",
                          help="run stored errors, timeouts and crashes again")
    campaign.add_argument("--allow-identity-change", action="store_true",
                          help="resume a store run under other rules, plans, models or package "
                          "version (recorded in the store)")
    campaign.add_argument("--no-progress", action="store_true", help="no progress bar")
    campaign.set_defaults(run=_cmd_campaign)

    report = commands.add_parser(
        "report", help="success rates and statistics of a campaign (Markdown, CSV, PNG)")
    report.add_argument("store", help="the campaign's SQLite results store")
    report.add_argument("--out", help="folder for STORE.csv, .md, .png (default: the store's; "
                        "created if missing)")
    report.set_defaults(run=_cmd_report)

    replay = commands.add_parser(
        "replay", help="re-run a stored campaign trial, check that it reproduces, show it")
    replay.add_argument("store", help="the campaign's SQLite results store")
    replay.add_argument("key", help="the trial's key, OBJECT/RANGE/INDEX/STRATEGY "
                        "(adagrasp report lists the failed ones)")
    _add_view_options(replay)
    replay.add_argument("--plot", help="write the fingertip/force/state-function figure (PNG)")
    replay.add_argument("--json", action="store_true", help="print the result as one JSON object")
    replay.set_defaults(run=_cmd_replay)

    graph = commands.add_parser("diagram", help="write the grasp diagram's system graph (DOT)")
    graph.add_argument("--out", default=str(Path("diagrams") / "grasp_diagram.dot"),
                       help="file to write (default diagrams/grasp_diagram.dot)")
    graph.set_defaults(run=_cmd_diagram)

    show = commands.add_parser("show", help="simulate the open hand over an object")
    show.add_argument("--scenario", help="a SceneConfig YAML file (see diagrams/)")
    _add_object_options(show, "pose error")
    show.add_argument("--time-step", type=float, help="plant time step, s")
    show.add_argument("--duration", type=float, default=1.0, help="simulated time, s")
    _add_view_options(show)
    show.set_defaults(run=_cmd_show)

    listing = commands.add_parser("objects", help="list the object database")
    listing.add_argument("--json", action="store_true", help="print JSON")
    listing.set_defaults(run=_cmd_objects)

    planned = commands.add_parser("plan", help="print an object's planned grasp")
    planned.add_argument("--object", required=True, help="object name")
    planned.add_argument("--json", action="store_true", help="print JSON")
    planned.set_defaults(run=_cmd_plan)

    plans = commands.add_parser(
        "plans", help="plan the catalog's grasps and write them (diagrams/planned_grasps.yaml), "
        "or check that the shipped ones are the planner's")
    target = plans.add_mutually_exclusive_group(required=True)
    target.add_argument("--out", help="YAML file to write, e.g. diagrams/planned_grasps.yaml")
    target.add_argument("--check", action="store_true",
                        help="plan again and compare with the shipped plans: exit 1 naming the "
                        "objects whose plan differs, 0 if none does")
    plans.add_argument("--objects", nargs="+",
                       help="plan only these again, keeping the file's others (with --check: "
                       "check only these; default: all)")
    plans.set_defaults(run=_cmd_plans)

    quality = commands.add_parser(
        "map", help="grasp-quality maps of an object's planned grasp (PNG, CSV, JSON)")
    quality.add_argument("--object", required=True, help="object name (see `adagrasp objects`)")
    quality.add_argument("--out", required=True, help="folder for the files (created if missing)")
    quality.add_argument("--range-mm", dest="range_mm", type=float, default=40.0,
                         help="half-width of the map, mm (at most 50)")
    quality.add_argument("--step-mm", dest="step_mm", type=float, default=5.0,
                         help="size of a square, mm")
    quality.add_argument("--theta-step-deg", dest="theta_step_deg", type=float, default=5.0,
                         help="angle step of the sweep of non-rotating bodies, degrees")
    quality.set_defaults(run=_cmd_map)

    rules = commands.add_parser(
        "compensation", help="derive the compensation rules of the catalog from their maps")
    rules.add_argument("--out", required=True, help="YAML file to write, e.g. "
                       "diagrams/compensation.yaml")
    rules.add_argument("--objects", nargs="+", help="only these objects (default: the catalog)")
    rules.set_defaults(run=_cmd_compensation)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``adagrasp`` console script; returns the exit code."""
    parser = _parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(argv)
    args.argv = argv
    try:
        return args.run(args)
    except ValueError as error:
        print(f"adagrasp: error: {error}", file=sys.stderr)
        return 2
    except RuntimeError as error:
        from adagrasp_drake.robot.arm_ik import ArmIKError

        if not isinstance(error, ArmIKError):
            raise
        print(f"adagrasp: {error}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # output piped into e.g. `head`, which stopped reading
        return 0


if __name__ == "__main__":
    sys.exit(main())

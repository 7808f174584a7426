"""A campaign's report, read from its results store: success rates, estimation errors, timing.

:func:`summarize` counts the stored trials per object x range x strategy (every stored trial
counts; one that did not finish, ``error``/``timeout``/``crashed``, is a failure and is also
counted apart), and gathers:

* the success rate per cell, per range and strategy, and per strategy overall, each with its
  Wilson 95 % interval;
* per range, a paired comparison of two strategies on the same poses and seeds (the first two
  of the campaign's, e.g. force coordination and adaptive): the pairs where only one succeeded,
  and the exact two-sided McNemar test (a binomial test on those discordant pairs);
* the errors redrawn at planning time because they put the object inside the open hand
  (:func:`adagrasp_drake.campaign.plan.plan_trials`), per range;
* the estimation error of the trials that estimated (``adaptive``): each component's first
  estimate (the pre-grasp's, before any compensation; a non-rotating body's position comes from its
  second pre-grasp, after the arm has turned it) against the true error, position
  ``|(Δx̂, Δŷ) - (Δx, Δy)|`` in mm and ``|Δθ̂ - Δθ|`` in degrees (modulo the body's symmetry
  period), mean and max per shape;
* the compensation chosen per range (none, finger, arm) and the failure reasons per strategy,
  with the ``pushed`` trials whose supervisor still lifted, held and shook the object (the judge
  fails a grasp made after the object moved more than ``max_pregrasp_push_mm``, whatever came
  of it);
* the mean simulated and wall-clock duration of a finished trial per strategy, the wall time
  from the first trial's start to the last one's end, and the busy part of it (while at least
  one trial ran: the span without the pauses between runs);
* the failed trials, each with the ``adagrasp replay`` command that re-runs it;
* the runs of the campaign, each with the manifest of what ran it (code, libraries, machine,
  the campaign's identity) and any allowed change of identity.

:func:`write_report` writes it as CSV and Markdown, and a PNG bar chart in the manner of the
paper's Figure 23 (one panel per range, the objects and then all of them along x, one bar per
strategy with its Wilson interval).
"""

from __future__ import annotations

import csv
import io
import math
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

from adagrasp_drake import objects
from adagrasp_drake.campaign.plan import CampaignConfig, object_ranges, plan_trials
from adagrasp_drake.control.messages import Phase
from adagrasp_drake.files import write_atomically
from adagrasp_drake.manifest import describe
from adagrasp_drake.sensing.pose_fit import wrap
from adagrasp_drake.campaign.store import RunRecord, TrialRow

Z95 = 1.959963984540054
"""The standard normal quantile of a two-sided 95 % interval."""
RANGE_ORDER = ("small", "medium", "large")
"""The default ranges' order; other names follow in order of appearance."""


@dataclass
class Cell:
    """The trials of one (object, range, strategy)."""

    trials: int = 0
    successes: int = 0
    unfinished: int = 0

    def add(self, row: TrialRow) -> None:
        self.trials += 1
        self.successes += row.success
        self.unfinished += row.status != "done"

    @property
    def rate(self) -> float:
        return self.successes / self.trials if self.trials else math.nan

    @property
    def interval(self) -> tuple[float, float]:
        """The Wilson score 95 % interval of the success rate (NaNs without trials)."""
        return wilson_interval(self.successes, self.trials)


def wilson_interval(successes: int, trials: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of ``successes`` out of ``trials`` (NaNs for no trials)."""
    if trials <= 0:
        return math.nan, math.nan
    p = successes / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    spread = math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials))
    half = z * spread / (1 + z * z / trials)
    # the bounds at 0 and at every trial are 0 and 1 exactly, not a rounding away from them
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return low, high


@dataclass(frozen=True)
class Paired:
    """One range's paired comparison of strategies ``a`` and ``b``: pairs (same object, range and
    trial index) both ran, those only ``a`` or only ``b`` succeeded in, and the exact two-sided
    McNemar p-value."""

    a: str
    b: str
    pairs: int
    only_a: int
    only_b: int
    p_value: float


def mcnemar(only_a: int, only_b: int) -> float:
    """The exact two-sided McNemar p-value: a binomial test of the discordant pairs at 1/2."""
    from scipy.stats import binomtest

    n = only_a + only_b
    return 1.0 if n == 0 else float(binomtest(only_a, n, 0.5).pvalue)


@dataclass
class ErrorStats:
    """Estimation errors of one shape: position (mm) and angle (deg) samples."""

    position_mm: list[float] = field(default_factory=list)
    angle_deg: list[float] = field(default_factory=list)


@dataclass
class Summary:
    """Everything the report shows (see the module docstring)."""

    objects: list[str]
    ranges: list[str]
    strategies: list[str]
    cells: dict[tuple[str, str, str], Cell]
    estimation: dict[str, ErrorStats]
    compensation: dict[str, Counter]
    reasons: dict[str, Counter]
    sim_time_s: dict[str, list[float]]
    wall_time_s: dict[str, list[float]]
    planned: int | None = None
    paired: dict[str, Paired] = field(default_factory=dict)
    redrawn: dict[str, int] = field(default_factory=dict)
    failed: list[tuple[str, str]] = field(default_factory=list)
    pushed_held: Counter = field(default_factory=Counter)
    """Per strategy, the ``pushed`` trials whose supervisor reached its ``success`` phase."""
    runs: list[RunRecord] = field(default_factory=list)
    store: str = "STORE"
    span: tuple[str, str] | None = None
    """When the first stored trial started and the last one finished (ISO 8601 UTC)."""
    busy_hours: float = 0.0
    """The hours of the span in which at least one trial ran (see :func:`busy_hours`)."""
    config: CampaignConfig | None = None
    """The campaign's configuration, as its store records it."""

    def total(self, *, object: str | None = None, error_range: str | None = None,
              strategy: str | None = None) -> Cell:
        """The trials of every cell matching the given keys, added up."""
        out = Cell()
        for (o, r, s), cell in self.cells.items():
            if object in (None, o) and error_range in (None, r) and strategy in (None, s):
                out.trials += cell.trials
                out.successes += cell.successes
                out.unfinished += cell.unfinished
        return out


def _ordered(names) -> list[str]:
    seen = list(dict.fromkeys(names))
    return sorted(seen, key=lambda n: (RANGE_ORDER.index(n) if n in RANGE_ORDER else 99,
                                       seen.index(n)))


def summarize(rows: list[TrialRow], config: CampaignConfig | None = None, *,
              runs: list[RunRecord] = (), store: str = "STORE") -> Summary:
    """The :class:`Summary` of a campaign's stored trials; with the campaign's ``config``, in
    its order of objects and strategies, and with the number of trials it plans; with the
    store's ``runs`` (their manifests) and its path ``store`` (for the replay commands)."""
    cells: dict[tuple[str, str, str], Cell] = defaultdict(Cell)
    estimation: dict[str, ErrorStats] = defaultdict(ErrorStats)
    compensation: dict[str, Counter] = defaultdict(Counter)
    reasons: dict[str, Counter] = defaultdict(Counter)
    sim_time: dict[str, list[float]] = defaultdict(list)
    wall_time: dict[str, list[float]] = defaultdict(list)
    failed, pushed_held = [], Counter()
    for row in rows:
        cells[row.object, row.error_range, row.strategy].add(row)
        if not row.success:
            reasons[row.strategy][row.failure_reason or "unknown"] += 1
            failed.append((row.key, row.failure_reason or "unknown"))
        if row.status != "done":
            continue
        sim_time[row.strategy].append(row.sim_time_s)
        wall_time[row.strategy].append(row.wall_time_s)
        result = row.result
        if row.failure_reason == "pushed" and _held(result):
            pushed_held[row.strategy] += 1
        if row.strategy == "adaptive":
            compensation[row.error_range][result["compensation"]] += 1
        if result.get("estimates"):
            _add_estimate(estimation[_shape(row.object)], first_estimate(result["estimates"]),
                          result["true_error"], objects.get(row.object).symmetry_period)
    names = list(dict.fromkeys(row.object for row in rows))
    strategies = list(dict.fromkeys(row.strategy for row in rows))
    planned, redrawn = None, {}
    if config is not None:
        names = [n for n in config.objects if n in names]
        strategies = [s for s in config.strategies if s in strategies]
        specs = plan_trials(config)
        planned = len(specs)
        for spec in specs:
            if spec.strategy == config.strategies[0]:
                redrawn[spec.error_range] = redrawn.get(spec.error_range, 0) + spec.redraws
    return Summary(objects=names, ranges=_ordered(r.error_range for r in rows),
                   strategies=strategies, cells=dict(cells), estimation=dict(estimation),
                   compensation=dict(compensation), reasons=dict(reasons),
                   sim_time_s=dict(sim_time), wall_time_s=dict(wall_time), planned=planned,
                   paired=_paired(rows, strategies), redrawn=redrawn, failed=failed,
                   pushed_held=pushed_held,
                   runs=list(runs), store=store,
                   span=(min(r.started_at for r in rows), max(r.finished_at for r in rows))
                   if rows else None,
                   busy_hours=busy_hours([(r.started_at, r.finished_at) for r in rows]),
                   config=config)


def _held(result: dict) -> bool:
    """Whether the trial's supervisor finished its lift, hold and shake."""
    phases = result.get("phases") or []
    return bool(phases) and phases[-1]["name"] == Phase.SUCCESS.value


def span_hours(span: tuple[str, str]) -> float:
    """The hours between a span's two ISO 8601 times."""
    start, end = (datetime.fromisoformat(t) for t in span)
    return (end - start).total_seconds() / 3600.0


def busy_hours(intervals: list[tuple[str, str]]) -> float:
    """The hours covered by the union of the (start, end) ISO 8601 intervals: the time in which
    at least one trial ran, so a campaign run in several sittings does not count its pauses."""
    spans = sorted((datetime.fromisoformat(a), datetime.fromisoformat(b)) for a, b in intervals)
    total, current = 0.0, None
    for start, end in spans:
        if current is not None and start <= current[1]:
            current = (current[0], max(current[1], end))
            continue
        if current is not None:
            total += (current[1] - current[0]).total_seconds()
        current = (start, end)
    if current is not None:
        total += (current[1] - current[0]).total_seconds()
    return total / 3600.0


def _paired(rows: list[TrialRow], strategies: list[str]) -> dict[str, Paired]:
    """Per range, the paired comparison of the first two strategies (none with fewer)."""
    if len(strategies) < 2:
        return {}
    a, b = strategies[:2]
    outcome = {(r.object, r.error_range, r.trial_index, r.strategy): r.success for r in rows}
    out = {}
    for band in _ordered(r.error_range for r in rows):
        keys = [(o, rr, i) for (o, rr, i, s) in outcome if rr == band and s == a
                and (o, rr, i, b) in outcome]
        only_a = sum(outcome[k + (a,)] and not outcome[k + (b,)] for k in keys)
        only_b = sum(outcome[k + (b,)] and not outcome[k + (a,)] for k in keys)
        out[band] = Paired(a, b, len(keys), only_a, only_b, mcnemar(only_a, only_b))
    return out


def _shape(name: str) -> str:
    return type(objects.get(name)).__name__.lower()


def first_estimate(estimates: list[dict]) -> dict:
    """Each component (``dx_mm``, ``dy_mm``, ``dtheta_deg``) from the first of a trial's
    ``estimates`` that determined it (None if none did)."""
    return {key: next((e[key] for e in estimates if e[key] is not None), None)
            for key in ("dx_mm", "dy_mm", "dtheta_deg")}


def estimate_errors(estimate: dict, truth: dict,
                    period: float | None) -> tuple[float | None, float | None]:
    """A JSON estimate's position error ``|(Δx̂, Δŷ) - (Δx, Δy)|`` (mm; None unless both were
    estimated) and angle error (degrees; None if not estimated), the turn taken modulo the body's
    symmetry ``period`` (rad; None for a rotating body, whose turn is no estimate): a turn by a
    whole period is the same pose."""
    position = angle = None
    if estimate["dx_mm"] is not None and estimate["dy_mm"] is not None:
        position = math.hypot(estimate["dx_mm"] - truth["dx_mm"],
                              estimate["dy_mm"] - truth["dy_mm"])
    if estimate["dtheta_deg"] is not None and period is not None:
        turn = math.radians(estimate["dtheta_deg"] - truth["dtheta_deg"])
        angle = abs(math.degrees(wrap(turn, period)))
    return position, angle


def _add_estimate(stats: ErrorStats, estimate: dict, truth: dict, period: float | None) -> None:
    """Add an estimate's :func:`estimate_errors` to ``stats``."""
    position, angle = estimate_errors(estimate, truth, period)
    if position is not None:
        stats.position_mm.append(position)
    if angle is not None:
        stats.angle_deg.append(angle)


def _percent(cell: Cell) -> str:
    if not cell.trials:
        return "-"
    low, high = cell.interval
    return (f"{cell.successes}/{cell.trials} ({100.0 * cell.rate:.0f}%, "
            f"{100.0 * low:.0f}-{100.0 * high:.0f}%)")


def _stats(values: list[float]) -> tuple[str, str]:
    if not values:
        return "-", "-"
    return f"{sum(values) / len(values):.2f}", f"{max(values):.2f}"


def success_table(summary: Summary) -> list[list[str]]:
    """Rows (header first): object, range, then each strategy's successes/trials (rate); the
    per-range totals and the overall total at the end."""
    rows = [["object", "range", *summary.strategies]]
    for name in summary.objects:
        for band in summary.ranges:
            if any((name, band, s) in summary.cells for s in summary.strategies):
                rows.append([name, band, *(_percent(summary.total(object=name, error_range=band,
                                                                  strategy=s))
                                           for s in summary.strategies)])
    for band in summary.ranges:
        rows.append(["all", band, *(_percent(summary.total(error_range=band, strategy=s))
                                    for s in summary.strategies)])
    rows.append(["all", "all", *(_percent(summary.total(strategy=s))
                                 for s in summary.strategies)])
    return rows


def markdown(summary: Summary) -> str:
    """The whole report as Markdown."""
    stored = summary.total().trials
    of = "" if summary.planned is None else f" of the {summary.planned} planned"
    out = ["# Campaign report", "", f"{stored} trials stored{of}, read from `{summary.store}` "
           f"by `adagrasp report {summary.store}`.", ""]
    if summary.config is not None:
        out += ["## Campaign", ""] + configuration_lines(summary.config) + [""]
    out += ["## Success rate (successes/trials, rate, Wilson 95 % interval)", ""]
    out += _md_table(success_table(summary))
    if summary.paired:
        first = next(iter(summary.paired.values()))
        out += ["", f"## Paired comparison: {first.b} against {first.a} on the same poses", "",
                "Exact two-sided McNemar test on the pairs (same object, range, trial) where only "
                "one strategy succeeded.", ""]
        rows = [["range", "pairs", f"only {first.a}", f"only {first.b}", "p-value"]]
        rows += [[band, str(p.pairs), str(p.only_a), str(p.only_b), f"{p.p_value:.3g}"]
                 for band, p in summary.paired.items()]
        out += _md_table(rows)
    if summary.redrawn:
        out += ["", "Pose errors redrawn at planning time because the object stood inside the "
                    "open hand before any strategy could act: "
                + ", ".join(f"{band} {n}" for band, n in summary.redrawn.items()) + "."]
    unfinished = summary.total().unfinished
    out += ["", f"Trials that did not finish (error, timeout, crash; counted as failures): "
                f"{unfinished}.", "",
            "## Estimation error (first estimate of each component vs truth)", ""]
    rows = [["shape", "estimates", "position mean mm", "position max mm", "angle mean deg",
             "angle max deg"]]
    for shape, stats in sorted(summary.estimation.items()):
        rows.append([shape, str(max(len(stats.position_mm), len(stats.angle_deg))),
                     *_stats(stats.position_mm), *_stats(stats.angle_deg)])
    out += _md_table(rows)
    out += ["", "## Compensation chosen (adaptive)", ""]
    rows = [["range", "none", "finger", "arm"]]
    for band in summary.ranges:
        counts = summary.compensation.get(band, Counter())
        rows.append([band, *(str(counts.get(k, 0)) for k in ("none", "finger", "arm"))])
    out += _md_table(rows)
    out += ["", "## Failure reasons", ""]
    rows = [["strategy", "reasons", "pushed, yet lifted and held"]]
    for strategy in summary.strategies:
        counts = summary.reasons.get(strategy, Counter())
        rows.append([strategy, ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) or "-",
                     str(summary.pushed_held.get(strategy, 0))])
    out += _md_table(rows)
    out += ["", "A trial is `pushed` when the object moved more than the scenario's "
                "`sequence.max_pregrasp_push_mm` before the grasp: the grasp then ran on a stale "
                "estimate, and fails whatever came of it. The last column counts those whose "
                "supervisor still lifted, held and shook the object."]
    out += ["", "## Duration of a finished trial", ""]
    rows = [["strategy", "trials", "mean simulated s", "mean wall s"]]
    for strategy in summary.strategies:
        sim, wall = summary.sim_time_s.get(strategy, []), summary.wall_time_s.get(strategy, [])
        rows.append([strategy, str(len(sim)), _stats(sim)[0], _stats(wall)[0]])
    out += _md_table(rows)
    if summary.span is not None:
        out += ["", f"The trials ran from {summary.span[0]} to {summary.span[1]}: "
                    f"{span_hours(summary.span):.2f} h of wall time, of which "
                    f"{summary.busy_hours:.2f} h with at least one trial running (the rest are "
                    "pauses between runs)."]
    out += ["", "## Failed trials", ""]
    out += [f"- {key} ({reason}): `adagrasp replay {summary.store} {key}`"
            for key, reason in summary.failed] or ["None."]
    out += ["", "## Runs (what ran the campaign)", ""]
    for run in summary.runs:
        out += [f"- {run.started_at}: " + "; ".join(describe(run.manifest))]
        if run.note:
            out += [f"  - note: {run.note}"]
    if not summary.runs:
        out += ["No run recorded (a store written before manifests were kept)."]
    return "\n".join(out) + "\n"


def configuration_lines(config: CampaignConfig) -> list[str]:
    """The campaign's configuration as Markdown list items (mm and degrees)."""
    if config.ranges:
        ranges = "; ".join(f"{r.name} Δp {r.shift_min_mm:g}-{r.shift_max_mm:g} mm, turns of "
                           f"non-rotating bodies within ±{r.angle_max_deg:g}°"
                           for r in config.ranges)
    else:
        ranges = ("from each object's compensation rule: small Δp <= ε1, medium ε1 < Δp <= ε2, "
                  "large ε2 < Δp <= 50 mm (turns up to θε, θε and half the symmetry period); "
                  "per object, Δp in mm (largest turn in degrees): "
                  + "; ".join(f"{name} " + ", ".join(
                      f"{r.shift_min_mm:g}-{r.shift_max_mm:g}"
                      + (f" (±{r.angle_max_deg:g}°)" if r.angle_max_deg else "")
                      for r in object_ranges(name, config)) for name in config.objects))
    return [f"- objects ({len(config.objects)}): {', '.join(config.objects)}",
            f"- strategies: {', '.join(config.strategies)}; {config.trials_per_cell} trials "
            f"per object, range and strategy; seed {config.seed}",
            f"- ranges: {ranges}",
            f"- trial wall-clock limit {config.trial_time_limit_s:g} s"]


def _md_table(rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(rows[0]) + " |", "|" + "---|" * len(rows[0])]
    return lines + ["| " + " | ".join(row) + " |" for row in rows[1:]]


def csv_text(summary: Summary) -> str:
    """One line per (object, range, strategy) cell, then the totals (object or range ``all``)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["object", "shape", "range", "strategy", "trials", "successes",
                     "success_rate", "wilson_low", "wilson_high", "unfinished"])
    keys = [(o, r) for o in summary.objects for r in summary.ranges]
    keys += [("all", r) for r in summary.ranges] + [("all", "all")]
    for name, band in keys:
        for strategy in summary.strategies:
            cell = summary.total(object=None if name == "all" else name,
                                 error_range=None if band == "all" else band, strategy=strategy)
            if cell.trials:
                low, high = cell.interval
                writer.writerow([name, "all" if name == "all" else _shape(name), band, strategy,
                                 cell.trials, cell.successes, f"{cell.rate:.4f}", f"{low:.4f}",
                                 f"{high:.4f}", cell.unfinished])
    return buffer.getvalue()


def figure_png(summary: Summary) -> bytes:
    """The bar chart: one panel per range, success rate (%) per object and over all of them
    ("all", at the right), a bar per strategy with its Wilson 95 % interval."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = summary.objects + ["all"]
    n = len(summary.ranges)
    fig, axes = plt.subplots(n, 1, figsize=(max(6.0, 0.7 * len(groups) + 2), 2.6 * n),
                             sharex=True, squeeze=False)
    width = 0.8 / max(len(summary.strategies), 1)
    for ax, band in zip(axes[:, 0], summary.ranges):
        for k, strategy in enumerate(summary.strategies):
            cells = [summary.total(object=None if o == "all" else o, error_range=band,
                                   strategy=strategy) for o in groups]
            rates = [0.0 if not c.trials else 100.0 * c.rate for c in cells]
            bounds = [tuple(100.0 * v for v in c.interval) if c.trials else (0.0, 0.0)
                      for c in cells]
            errors = [[r - low for r, (low, _) in zip(rates, bounds)],
                      [high - r for r, (_, high) in zip(rates, bounds)]]
            xs = [i + (k - (len(summary.strategies) - 1) / 2) * width for i in range(len(groups))]
            ax.bar(xs, rates, width, yerr=errors, capsize=2, error_kw={"elinewidth": 0.8},
                   label=strategy)
        ax.axvline(len(groups) - 1.5, color="0.6", linewidth=0.8)
        ax.set_ylim(0, 105)
        ax.set_ylabel("success %")
        ax.set_title(f"{band} pose error (bars: Wilson 95 % interval)", fontsize=10)
        ax.grid(axis="y", alpha=0.3)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), fontsize=8, frameon=False)
    axes[-1, 0].set_xticks(range(len(groups)))
    axes[-1, 0].set_xticklabels(groups, rotation=45, ha="right", fontsize=8)
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 1.0 - 0.12 / n))
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    plt.close(fig)
    return buffer.getvalue()


def write_report(summary: Summary, folder: str | Path, stem: str) -> tuple[Path, Path, Path]:
    """Write ``stem.csv``, ``stem.md`` and ``stem.png`` into ``folder`` (all or none)."""
    folder = Path(folder)
    files = {folder / f"{stem}.csv": csv_text(summary).encode(),
             folder / f"{stem}.md": markdown(summary).encode(),
             folder / f"{stem}.png": figure_png(summary)}
    write_atomically(files)
    return tuple(files)

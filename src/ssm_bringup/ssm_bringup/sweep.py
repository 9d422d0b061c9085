"""``ssm-sweep GRID.yaml``: a parameter sweep over supervisor parameters, approaches, paths, participants, seeds.

    ssm-sweep GRID.yaml [--out build/sweep/<grid name>] [--backend local|ray] [--address auto|ray://...]
                        [--jobs N] [--resume] [--dry-run] [--quiet]

The grid file (example: ``ssm_bringup/data/sweep_example.yaml``) has ``design`` (``grid``: every
combination; ``random``: ``samples`` draws seeded by ``seed``), ``fixed`` (values of every run) and ``sweep``
(each name with a list of values; a random design also takes ``{uniform: [low, high]}`` and
``{integers: [low, high]}``). A name is a run field (``RUN_FIELDS``) or a supervisor parameter
(``ssm_supervisor.params.parameter_specs``, applied as ``RunSpec.overrides``). Every name and value is
checked, and every run's parameters resolved (``study_plan.resolve_parameters``), before any run starts:
an unknown name or a value of the wrong type exits 2 naming it.

The runs go through ``batch_runner.run_batch`` (``batch_run.run_one``; ``<out>/runs.jsonl``, ``--resume``).
Output in ``--out``: ``sweep.csv`` (a tidy table, one row per run: the run's fields, the swept parameters
and the metrics as columns), ``plots/<name>.png`` (each metric against each swept name with more than one
value, one colour per approach). Exit status 0 when every run finished, 1 when some failed (their rows have
``status`` failed and ``error``) or the backend was lost (resumable), 2 on a bad grid or options, 130 on
Ctrl-C (resumable).
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from human_tracker.paths import load_floor_plan
from panda_sim_bridge.tasks import load_task
from ssm_bringup.batch_run import APPROACH_NAMES, C_ACT_WS_OF_HUMAN, PAPER_METRICS, RunError, RunSpec, run_one
from ssm_bringup.batch_runner import (
    BACKENDS,
    RESULTS_FILE,
    BatchInterrupted,
    Progress,
    Record,
    clock_text,
    run_batch,
)
from ssm_bringup.config import cell_robots
from ssm_bringup.study_plan import (
    StudyDesign,
    StudyPlanError,
    load_design,
    resolve_parameters,
    start_fraction,
)
from ssm_supervisor.params import parameter_specs

DATA_EXAMPLE = Path(__file__).parent / "data" / "sweep_example.yaml"
DESIGNS = ("grid", "random")
# Run fields a grid may set or sweep, with their types (RunSpec fields; "seed" sets camera_seed and where the
# walker starts, study_plan.start_fraction(seed, participant, test, approach); "test" picks data/study.yaml's
# task and path of that test unless "task" / "path" are given).
RUN_FIELDS: dict[str, tuple[type, ...]] = {
    "test": (str,),
    "approach": (int, str),
    "participant": (int,),
    "seed": (int,),
    "task": (str,),
    "path": (str,),
    "path_file": (str,),
    "mode": (str,),
    "camera": (bool,),
    "max_time_s": (float, int),
    "cohort_seed": (int,),
    "robot": (str,),  # panda, or a robot with a layer in ssm_bringup config/robots (its own tasks)
}
DEFAULT_TEST = "A"  # the test of data/study.yaml whose task and path a grid without "test" uses
MODES = ("kinematic", "dynamic")  # panda_sim_bridge.sim_step.RobotSim modes
PARAMETER_TYPES: dict[str, tuple[type, ...]] = {
    "double": (float, int),
    "integer": (int,),
    "bool": (bool,),
    "string": (str,),
}
RESERVED_PARAMETERS = ("approach",)  # set by the run field "approach" (its parameter file), not overridden
SAFETY_METRICS = (
    "min_clearance_m",
    "min_clearance_moving_m",
    "contacts",
    "contact_time_s",
    "violations",  # fluency_logger.contact_rule (Approaches 1-4: the contacts)
    "permitted_contacts",  # Approach 5: contacts below the body region's v_perm
    "max_contact_speed_ratio",
    "surface_contacts",
)
METRIC_COLUMNS = (
    *PAPER_METRICS,
    C_ACT_WS_OF_HUMAN,
    *SAFETY_METRICS,
    "completed",
    "sim_time_s",
    "stops_engaged",
)
PLOT_METRICS = (
    "T_TIME_s",
    "R_IDLE_pct",
    "C_ACT_WS_pct",
    "R_STOPS_n",
    "t_s_s",
    "min_clearance_moving_m",
    "violations",
)
PLOT_COLUMNS = 4  # subplots per row of a sweep plot
PLOT_CELL_IN = (3.2, 2.8)  # width, height of one subplot [inch]: readable tick labels at PLOT_DPI
PLOT_DPI = 80
INTERRUPTED_EXIT = 130  # Ctrl-C: the shells' 128 + SIGINT
BAR_WIDTH = 24  # characters of the progress bar


class GridError(ValueError):
    """A grid file that cannot be run: unknown name, wrong-typed value, bad design."""


@dataclass(frozen=True)
class Grid:
    """A checked grid file: design, sample count and seed (random), fixed values, swept values."""

    design: str
    fixed: dict[str, Any]
    sweep: dict[str, Any]  # name -> list of values, or (random) {"uniform"|"integers": [low, high]}
    samples: int = 0
    seed: int = 0
    source: str = ""
    names: tuple[str, ...] = field(default=())  # the swept names, in file order


# ----- the grid file ----------------------------------------------------------------------------------------
def load_grid(path: str | Path) -> Grid:
    """Read and check a grid file (module docstring); GridError naming the first bad entry."""
    try:
        doc = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise GridError(f"cannot read {path}: {exc}") from exc
    if not isinstance(doc, Mapping):
        raise GridError(f"{path}: expected a mapping with design, fixed and sweep")
    unknown = sorted(set(doc) - {"design", "samples", "seed", "fixed", "sweep"})
    if unknown:
        raise GridError(f"{path}: unknown key(s) {unknown} (expected design, samples, seed, fixed, sweep)")
    design = doc.get("design", "grid")
    if design not in DESIGNS:
        raise GridError(f"{path}: design must be one of {DESIGNS}, got {design!r}")
    fixed, sweep = dict(doc.get("fixed") or {}), dict(doc.get("sweep") or {})
    if not sweep:
        raise GridError(f"{path}: 'sweep' must name at least one parameter with its values")
    for name, value in fixed.items():
        check_value(name, value, "fixed")
    for name, values in sweep.items():
        check_sweep_entry(name, values, design)
    samples = _int_option(doc, "samples", 0 if design == "grid" else None)
    if design == "random" and samples < 1:
        raise GridError(f"{path}: a random design needs samples >= 1")
    return Grid(design, fixed, sweep, samples, _int_option(doc, "seed", 0), str(path), tuple(sweep))


def _int_option(doc: Mapping, name: str, default: int | None) -> int:
    value = doc.get(name, default)
    if not isinstance(value, int) or isinstance(value, bool):
        raise GridError(f"{name} must be an integer, got {value!r}")
    return value


def check_sweep_entry(name: str, values: Any, design: str) -> None:
    """A swept entry: a non-empty list of valid values, or (random design) a range of valid bounds."""
    if isinstance(values, Mapping):
        if design != "random" or set(values) not in ({"uniform"}, {"integers"}):
            raise GridError(
                f"sweep.{name}: a range ({{uniform: [low, high]}} or {{integers: [low, high]}}) needs "
                f"design: random; otherwise give a list of values"
            )
        ((kind, bounds),) = values.items()
        numbers = isinstance(bounds, list) and len(bounds) == 2 and all(_is_number(b) for b in bounds)
        if not numbers or bounds[0] > bounds[1]:
            raise GridError(f"sweep.{name}.{kind}: expected [low, high] numbers, low <= high, got {bounds!r}")
        for b in bounds:
            check_value(name, float(b) if kind == "uniform" else b, "sweep")
        return
    if not isinstance(values, list) or not values:
        raise GridError(f"sweep.{name}: expected a non-empty list of values, got {values!r}")
    for v in values:
        check_value(name, v, "sweep")


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def check_value(name: str, value: Any, where: str) -> None:
    """One value of a run field or supervisor parameter, by type (GridError naming both)."""
    if name in RUN_FIELDS:
        _check_type(name, value, RUN_FIELDS[name], where)
        _check_run_field(name, value, where)
        return
    kinds = {s.name: s.kind for s in parameter_specs()}
    if name not in kinds or name in RESERVED_PARAMETERS:
        raise GridError(
            f"{where}.{name}: unknown name: neither a run field ({', '.join(RUN_FIELDS)}) nor a supervisor "
            f"parameter (ssm_supervisor.params.parameter_specs(), e.g. zones.v_h_m_s)"
        )
    kind = kinds[name]
    if kind.endswith("_array"):
        if not isinstance(value, list) or not value:
            raise GridError(f"{where}.{name}: expected a non-empty list ({kind}), got {value!r}")
        for item in value:
            _check_type(name, item, PARAMETER_TYPES[kind.removesuffix("_array")], where)
    else:
        _check_type(name, value, PARAMETER_TYPES[kind], where)


def _check_type(name: str, value: Any, types: tuple[type, ...], where: str) -> None:
    if isinstance(value, bool) and bool not in types or not isinstance(value, types):
        expected = " or ".join(t.__name__ for t in types)
        raise GridError(f"{where}.{name}: expected {expected}, got {type(value).__name__} {value!r}")


def _check_run_field(name: str, value: Any, where: str) -> None:
    if name == "approach" and approach_number(value) is None:
        raise GridError(f"{where}.approach: expected one of {APPROACH_NAMES}, got {value!r}")
    if name == "mode" and value not in MODES:
        raise GridError(f"{where}.mode: expected one of {MODES}, got {value!r}")
    if name == "participant" and value < 0 or name == "max_time_s" and value <= 0:
        raise GridError(
            f"{where}.{name}: must be {'>= 0' if name == 'participant' else '> 0'}, got {value!r}"
        )


def approach_number(value: Any) -> int | None:
    """An approach given as its number or its parameter-file name (``APPROACH_NAMES``); None if neither."""
    if isinstance(value, int) and value in APPROACH_NAMES:
        return value
    return {v: k for k, v in APPROACH_NAMES.items()}.get(value) if isinstance(value, str) else None


# ----- the runs ---------------------------------------------------------------------------------------------
def points(grid: Grid) -> list[dict[str, Any]]:
    """The swept values of every run: the full grid (file order, last name fastest) or ``samples`` draws."""
    if grid.design == "grid":
        return [
            dict(zip(grid.names, combo, strict=True)) for combo in itertools.product(*grid.sweep.values())
        ]
    rng = np.random.default_rng(grid.seed)
    return [{n: _draw(rng, grid.sweep[n]) for n in grid.names} for _ in range(grid.samples)]


def _draw(rng: np.random.Generator, entry: Any) -> Any:
    if isinstance(entry, list):
        return entry[int(rng.integers(len(entry)))]
    ((kind, (low, high)),) = entry.items()
    if kind == "uniform":
        return float(rng.uniform(float(low), float(high)))
    return int(rng.integers(int(low), int(high), endpoint=True))


def spec_of(values: Mapping[str, Any], design: StudyDesign) -> RunSpec:
    """The RunSpec of one run from its fixed and swept values (defaults: data/study.yaml's Test A and run
    options; a test it lacks needs ``task`` and ``path``)."""
    run = {k: values[k] for k in RUN_FIELDS if k in values}
    test = str(run.get("test", DEFAULT_TEST))
    default = design.tests.get(test)
    if default is None and not {"task", "path"} <= set(run):
        raise GridError(
            f"test {test!r} is not in data/study.yaml ({sorted(design.tests)}): give task and path"
        )
    approach = approach_number(run.get("approach", 1))
    participant, seed = int(run.get("participant", 0)), int(run.get("seed", 0))
    return RunSpec(
        test=test,
        approach=approach,
        participant=participant,
        cohort_seed=int(run.get("cohort_seed", design.cohort_seed)),
        task=str(run["task"] if "task" in run else default.task),
        path=str(run["path"] if "path" in run else default.path),
        path_file=run.get("path_file"),
        overrides=tuple((k, _param_value(v)) for k, v in values.items() if k not in RUN_FIELDS),
        start_fraction=start_fraction(seed, participant, test, approach),
        mode=str(run.get("mode", design.run["mode"])),
        camera=bool(run.get("camera", design.run["camera"])),
        camera_seed=seed,
        max_time_s=float(run.get("max_time_s", design.run["max_time_s"])),
        clearance_period_s=float(design.run["clearance_period_s"]),
        robot=str(run.get("robot", "panda")),
    )


def _param_value(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


def plan(grid: Grid) -> tuple[list[RunSpec], list[dict[str, Any]]]:
    """Every run's spec (parameters resolved; tasks and paths loaded: GridError) and its swept values."""
    swept = points(grid)
    design = load_design()
    try:
        specs = [spec_of({**grid.fixed, **p}, design) for p in swept]
        check_files(specs)
        return resolve_parameters(specs), swept
    except (RunError, StudyPlanError, OSError, ValueError) as exc:
        raise GridError(f"{grid.source}: {exc}") from exc


def check_files(specs: Sequence[RunSpec]) -> None:
    """Load every distinct task and walking path once (their errors before any run starts)."""
    for robot, task in sorted({(s.robot, s.task) for s in specs}):
        if robot not in cell_robots():
            raise GridError(f"robot must be one of {cell_robots()}, got {robot!r}")
        load_task(task, robot=robot)
    for path_file, path in sorted({(s.path_file or "", s.path) for s in specs}):
        load_floor_plan(path_file or None).path(path)


# ----- the table and the plots ------------------------------------------------------------------------------
SPEC_COLUMNS = (
    "test",
    "approach",
    "participant",
    "seed",
    "task",
    "path",
    "path_file",
    "mode",
    "camera",
    "max_time_s",
)


def tidy_rows(records: Sequence[Record], swept: Sequence[Mapping[str, Any]], grid: Grid) -> list[dict]:
    """One row per run: index, key, status, the run's fields, every swept and fixed parameter, the metrics."""
    params = [n for n in (*grid.fixed, *grid.names) if n not in RUN_FIELDS]
    rows = []
    for i, (rec, point) in enumerate(zip(records, swept, strict=True)):
        spec, values = rec.spec, {**grid.fixed, **point}
        row = {"run": i, "key": rec.key, "status": rec.status}
        row.update({c: spec.get(c) for c in SPEC_COLUMNS if c != "seed"})
        row["seed"] = spec.get("camera_seed")
        row.update({n: _cell(values[n]) for n in dict.fromkeys(params)})
        row.update(metric_values(rec.result))
        row["wall_s"] = rec.meta.get("wall_s")
        row["error"] = rec.error.strip().splitlines()[-1] if rec.error else ""
        rows.append(row)
    return rows


def _cell(value: Any) -> Any:
    return json.dumps(value) if isinstance(value, list | tuple) else value


def metric_values(result: Mapping | None) -> dict[str, Any]:
    """The metric columns of one run's result (None for a failed run)."""
    if result is None:
        return dict.fromkeys(METRIC_COLUMNS)
    out = {m: result["paper"].get(m) for m in (*PAPER_METRICS, C_ACT_WS_OF_HUMAN)}
    out.update({m: result["safety"].get(m) for m in SAFETY_METRICS})
    out.update(
        completed=result["completed"],
        sim_time_s=result["sim_time_s"],
        stops_engaged=result["counts"]["stops_engaged"],
    )
    return out


def write_csv(rows: Sequence[Mapping], path: Path) -> None:
    """The tidy table as CSV (columns of the first row)."""
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def write_plots(rows: Sequence[Mapping], names: Sequence[str], folder: Path) -> list[Path]:
    """``folder/<name>.png``: each metric of ``PLOT_METRICS`` against each swept name with > 1 value."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    done = [r for r in rows if r["status"] == "done"]
    written = []
    for name in names:
        column = "seed" if name == "seed" else name
        if len({json.dumps(r[column]) for r in done}) < 2:
            continue
        rows_n = -(-len(PLOT_METRICS) // PLOT_COLUMNS)
        fig, axes = plt.subplots(
            rows_n,
            PLOT_COLUMNS,
            figsize=(PLOT_CELL_IN[0] * PLOT_COLUMNS, PLOT_CELL_IN[1] * rows_n),
            squeeze=False,
        )
        for ax, metric in zip(axes.flat, PLOT_METRICS, strict=False):
            _scatter(ax, done, column, metric)
        for ax in list(axes.flat)[len(PLOT_METRICS) :]:
            ax.set_visible(False)
        axes[0][0].legend(fontsize=7)
        fig.suptitle(f"ssm-sweep: metrics against {name}")
        fig.tight_layout()
        path = folder / f"{name.replace('.', '_')}.png"
        fig.savefig(path, dpi=PLOT_DPI)
        plt.close(fig)
        written.append(path)
    return written


def _scatter(ax, rows: Sequence[Mapping], column: str, metric: str) -> None:
    """One metric against one column, a colour per approach; categorical columns at positions 0, 1, ..."""
    numeric = all(isinstance(r[column], int | float) and not isinstance(r[column], bool) for r in rows)
    labels = sorted({str(r[column]) for r in rows})
    for approach in sorted({r["approach"] for r in rows}):
        mine = [r for r in rows if r["approach"] == approach and r[metric] is not None]
        x = [float(r[column]) if numeric else labels.index(str(r[column])) for r in mine]
        ax.scatter(x, [float(r[metric]) for r in mine], s=12, label=f"A{approach}")
    if not numeric:
        ax.set_xticks(range(len(labels)), labels, rotation=30, fontsize=7)
    ax.set_xlabel(column, fontsize=8)
    ax.set_title(metric, fontsize=9)


# ----- progress and CLI -------------------------------------------------------------------------------------
class SweepProgress:
    """A progress bar on stderr: runs done/total, elapsed, ETA, contacts and failed runs so far."""

    def __init__(self, enabled: bool = True, stream=None) -> None:
        self.enabled, self.stream = enabled, stream or sys.stderr
        self.contacts = self.failed = 0

    def __call__(self, event: Progress) -> None:
        result = event.record.result
        self.failed += result is None
        self.contacts += (
            int(result["safety"].get("violations", result["safety"]["contacts"])) if result else 0
        )
        if not self.enabled:
            return
        fresh = event.done - event.resumed
        left = event.total - event.done
        eta = event.elapsed_s / fresh * left if fresh > 0 else float("nan")
        filled = round(BAR_WIDTH * event.done / max(event.total, 1))
        self.stream.write(
            f"\r[ssm-sweep] [{'#' * filled}{'.' * (BAR_WIDTH - filled)}] {event.done}/{event.total} runs | "
            f"{clock_text(event.elapsed_s)} elapsed | ETA {clock_text(eta)} | violations {self.contacts} | "
            f"failed {self.failed}"
        )
        if event.done == event.total:
            self.stream.write("\n")
        self.stream.flush()


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="ssm-sweep",
        description="Sweep supervisor parameters, approaches, paths, participants and seeds (a grid or a "
        "random design); write a tidy table and plots of every metric against every swept name.",
    )
    p.add_argument("grid", help="grid YAML (example: ssm_bringup/data/sweep_example.yaml)")
    p.add_argument("--out", default=None, help="output folder (default: build/sweep/<grid file name>)")
    p.add_argument("--backend", choices=BACKENDS, default="local", help="local processes (default) or ray")
    p.add_argument("--address", default=None, help="ray cluster ('auto', 'ray://HOST:10001'); default: local")
    p.add_argument("--jobs", type=int, default=None, help="processes / local Ray CPUs (default: all cores)")
    p.add_argument(
        "--resume", action="store_true", help=f"keep the runs of <out>/{RESULTS_FILE}, run the rest"
    )
    p.add_argument(
        "--dry-run", action="store_true", help="check the grid, print the number of runs, run none"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def run_sweep(args: argparse.Namespace) -> int:
    """Check and plan the grid, run it, write the table and the plots; the exit status."""
    grid = load_grid(args.grid)
    specs, swept = plan(grid)
    out = Path(args.out or Path("build") / "sweep" / Path(args.grid).stem)
    print(f"ssm-sweep: {grid.design} design, {len(specs)} runs over {', '.join(grid.names)}")
    if args.dry_run:
        return 0
    records = run_batch(
        run_one,
        specs,
        backend=args.backend,
        address=args.address,
        jobs=args.jobs,
        results_path=out / RESULTS_FILE,
        resume=args.resume,
        progress=SweepProgress(enabled=not args.quiet),
    )
    rows = tidy_rows(records, swept, grid)
    write_csv(rows, out / "sweep.csv")
    plots = write_plots(rows, grid.names, out / "plots")
    failed = sum(r["status"] != "done" for r in rows)
    contacts = sum(int(r["violations"] or 0) for r in rows)
    print(f"ssm-sweep: {len(rows)} runs, {failed} failed, {contacts} violations; wrote {out / 'sweep.csv'}")
    print(f"ssm-sweep: {len(plots)} plots in {out / 'plots'}")
    return 1 if failed else 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.jobs is not None and args.jobs < 1:
        parser.error(f"--jobs must be >= 1, got {args.jobs}")
    if args.address and args.backend != "ray":
        parser.error("--address needs --backend ray")
    try:
        return run_sweep(args)
    except BatchInterrupted as exc:
        print(f"ssm-sweep: error: {exc}; run the same command with --resume to continue", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("\nssm-sweep: interrupted; run the same command with --resume to continue", file=sys.stderr)
        return INTERRUPTED_EXIT
    except (GridError, ValueError) as exc:
        print(f"ssm-sweep: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

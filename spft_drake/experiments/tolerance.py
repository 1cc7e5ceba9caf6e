"""``spft experiment tolerance``: how precisely must the machine be built, and which model must be calibrated?

A campaign over ``machines`` as-built machines drawn from the scenario's
tolerances (``station.as_built``: joint-centre error, load-cell offset and
gain, the legs' mass spread; machine i is seeded ``seed + i``, so any one can
be rerun alone with ``--set "machines: 1, seed: SEED"``). For each machine, one
task (``measure_machine``):

1. the n = 18 gravity calibration on the simulated station (the same
   unloaded poses as ``spft simulate``'s, averaged), identified with the
   paper's model and with the extended one;
2. held-out unloaded poses (uniform over the workspace, the same set on every
   machine), compensated with each model: the error is the compensated wrench
   (the truth is zero);
3. the same poses with the known load hung (``held_out.load``): the error is
   the compensated wrench less the load's weight wrench at the true pose.

Each machine's figure is its worst held-out pose (force magnitude and torque
magnitude of the error); the campaign gives their distribution per model
(median, 90th and 99th percentile, the fraction within ``targets``). The
tasks run on Dask (``campaign.run_campaign``): an embedded local cluster by
default, ``--scheduler`` for a cluster, ``--serial`` in process; the results
are the same on each.
"""

import dataclasses
import functools
import math
import time
from pathlib import Path

import numpy as np

from spft_drake.core.calibration_poses import calibration_poses
from spft_drake.core.gravity import weight_wrench
from spft_drake.experiments import markdown as md
from spft_drake.experiments.campaign import CampaignRun, check_engine, run_campaign
from spft_drake.experiments.measure import identify, measure_poses, pose_means
from spft_drake.experiments.outputs import OutputFolder, station_parameters
from spft_drake.experiments.scenario import CalibrationSettings, MotionConfig
from spft_drake.schema import integer, number
from spft_drake.stations.scenario import StationScenario

EXPERIMENT = "tolerance"
MODELS = ("paper", "extended")
#: Quantiles of the worst-pose errors the summary gives.
QUANTILES = (0.5, 0.9, 0.99)
#: The load-cell noise seed of the loaded run is the machine's seed plus this.
LOADED_NOISE_SEED_OFFSET = 1 << 31


def _fast_motion() -> MotionConfig:
    return MotionConfig(max_speed=0.1, max_angular_speed=0.3, settle_time=0.2)


@dataclasses.dataclass
class HeldOut:
    """The held-out poses every machine is checked at.

    Attributes:
        poses: Uniform random poses over the workspace.
        samples_per_pose: Samples averaged at each.
        load: The known load hung for the loaded check (a payload of the multibody data).
        seed: Seed of the poses (the same set for every machine).
    """

    poses: int = integer(12, ge=1, le=10000)
    samples_per_pose: int = integer(200, ge=1, le=100000)
    load: str = "known_load_15kg"
    seed: int = integer(5, ge=0, le=2**31 - 1)


@dataclasses.dataclass
class Targets:
    """What a machine must hold at its worst held-out pose, loaded and unloaded.

    Attributes:
        force: Force error magnitude, N.
        torque: Torque error magnitude, N·m.
    """

    force: float = number(10.0, gt=0.0, le=1e5, unit="N")
    torque: float = number(2.0, gt=0.0, le=1e5, unit="N·m")


@dataclasses.dataclass
class ToleranceScenario:
    """``spft experiment tolerance``: see the module docstring.

    Attributes:
        station: The simulated station; its ``as_built`` section holds the
            tolerances (its ``seed`` is replaced by each machine's).
        motion: Moves and settling.
        calibration: The gravity calibration of each machine.
        held_out: The held-out check.
        targets: What counts as meeting the target.
        machines: How many as-built machines.
        seed: Machine i is drawn (and its noise seeded) with ``seed + i``.
        fail_machine: Index of a machine whose task raises on purpose: a
            rehearsal of the engine's error path (-1, the default: none).
        quick: YAML overrides applied by ``--quick``.
    """

    station: StationScenario = dataclasses.field(default_factory=StationScenario)
    motion: MotionConfig = dataclasses.field(default_factory=_fast_motion)
    calibration: CalibrationSettings = dataclasses.field(default_factory=CalibrationSettings)
    held_out: HeldOut = dataclasses.field(default_factory=HeldOut)
    targets: Targets = dataclasses.field(default_factory=Targets)
    machines: int = integer(40, ge=1, le=100000)
    seed: int = integer(1000, ge=0, le=2**31 - 1)
    fail_machine: int = integer(-1, ge=-1, le=100000)
    quick: str = ""

    def check_ranges(self, geometry, path) -> None:
        """The load must be a payload; ``fail_machine`` must name a machine of the campaign (or -1)."""
        from spft_drake.experiments import scenario as sc

        sc._check_load(self.held_out.load, path, "held_out.load", allow_empty=False, station=self.station)
        sc._check_int(self, "fail_machine", -1, self.machines - 1, path)


def machine_station(scenario: ToleranceScenario, index: int) -> StationScenario:
    """Machine ``index``'s station: the scenario's tolerances drawn with seed ``seed + index``."""
    seed = scenario.seed + index
    station = scenario.station
    return dataclasses.replace(
        station,
        as_built=dataclasses.replace(station.as_built, seed=seed),
        sensors=dataclasses.replace(station.sensors, seed=seed),
    )


def task_arguments(scenario: ToleranceScenario) -> tuple[list, list[str]]:
    """(arguments, labels) of the campaign's tasks: ``(scenario as YAML text, machine index)`` each.

    The scenario crosses the wire as text: its plant configuration is a
    pydrake object, which does not pickle, and YAML is the scenario's own
    form (``yaml_dump_typed`` round-trips it exactly).
    """
    from pydrake.common.yaml import yaml_dump_typed

    text = yaml_dump_typed(scenario)
    arguments = [(text, i) for i in range(scenario.machines)]
    return arguments, [f"machine seed {scenario.seed + i}" for i in range(scenario.machines)]


@functools.lru_cache(maxsize=4)
def _scenario_of(text: str) -> ToleranceScenario:
    from pydrake.common.yaml import yaml_load_typed

    return yaml_load_typed(schema=ToleranceScenario, data=text)


def measure_machine(argument) -> dict:
    """One machine's task: calibrate, check the held-out poses, unloaded and loaded (module docstring).

    Args:
        argument: ``(scenario YAML text, index)`` (``task_arguments``).

    Returns:
        Plain numbers and numpy arrays (what crosses the wire).
    """
    from spft_drake.stations.machine import resolve_machine

    text, index = argument
    scenario = _scenario_of(text)
    seed = scenario.seed + index
    if index == scenario.fail_machine:
        raise RuntimeError(f"machine {index} (seed {seed}): a failure rehearsed by fail_machine")
    wall0 = time.perf_counter()
    station = machine_station(scenario, index)
    machine = resolve_machine(station)
    nominal = machine.nominal
    cal = calibration_poses(nominal, scenario.calibration.n_poses)
    held = held_out_poses(scenario, nominal)
    n = cal.shape[0]
    counts = [scenario.calibration.samples_per_pose] * n + [scenario.held_out.samples_per_pose] * held.shape[0]
    unloaded = measure_poses(station, np.vstack([cal, held]), counts, motion=scenario.motion, noise_seed=seed)
    loaded_station = dataclasses.replace(station, payloads=[*station.payloads, scenario.held_out.load])
    loaded = measure_poses(
        loaded_station,
        held,
        scenario.held_out.samples_per_pose,
        motion=scenario.motion,
        noise_seed=seed + LOADED_NOISE_SEED_OFFSET,
    )
    payload = machine.multibody.payloads[scenario.held_out.load]
    expected = weight_wrench(payload.mass * nominal.gravity, np.asarray(payload.barycenter), loaded.true_poses)
    means_u = pose_means(nominal, unloaded)
    means_l = pose_means(nominal, loaded)
    calibration_means = means_u.rows(slice(0, n))
    out = {
        "index": index,
        "seed": seed,
        "true_weight": machine.weight,
        "leg_mass": [machine.as_built.legs.cylinder_mass, machine.as_built.legs.rod_mass],
        "simulated_time": unloaded.simulated_time + loaded.simulated_time,
    }
    for kind in MODELS:
        model = identify(nominal, calibration_means, model=kind).model
        error_u = model.compensate(means_u.poses[n:], means_u.wrenches[n:])
        error_l = model.compensate(means_l.poses, means_l.wrenches) - expected
        out[kind] = {
            "weight": model.weight,
            "unloaded_force": float(np.max(np.linalg.norm(error_u[:, :3], axis=1))),
            "unloaded_torque": float(np.max(np.linalg.norm(error_u[:, 3:], axis=1))),
            "loaded_force": float(np.max(np.linalg.norm(error_l[:, :3], axis=1))),
            "loaded_torque": float(np.max(np.linalg.norm(error_l[:, 3:], axis=1))),
        }
    out["wall_time"] = time.perf_counter() - wall0
    return out


def held_out_poses(scenario: ToleranceScenario, nominal) -> np.ndarray:
    """The held-out poses: uniform over the workspace, the same for every machine."""
    return nominal.sample_workspace(scenario.held_out.poses, np.random.default_rng([scenario.held_out.seed, 0]))


def worst(result: dict, kind: str, what: str) -> float:
    """A machine's worst held-out force (``what`` = force) or torque error, loaded or unloaded, whichever is larger."""
    return max(result[kind][f"unloaded_{what}"], result[kind][f"loaded_{what}"])


def run_tolerance(
    scenario: ToleranceScenario,
    *,
    output_dir=None,
    source: str = "",
    engine: str = "local",
    workers: int | None = None,
    progress=None,
    progress_bar: bool = True,
) -> dict:
    """Run the campaign; write the output folder (also when some machines failed). Returns the summary."""
    say = progress or (lambda _line: None)
    wall0 = time.perf_counter()
    check_engine(engine)  # an unreachable scheduler is one line, before anything runs
    arguments, labels = task_arguments(scenario)
    say(f"spft experiment tolerance: {scenario.machines} as-built machines, on {engine}")
    run = run_campaign(
        measure_machine, arguments, labels, engine=engine, workers=workers, say=say, progress_bar=progress_bar
    )
    results = [o.result for o in run.outcomes if o.ok]
    summary = _summary(scenario, run, results, source, time.perf_counter() - wall0)
    for o in run.failed:
        say(f"  FAILED {o.label}: {o.error}")
    if output_dir is not None:
        _write(Path(output_dir), summary, results)
    return summary


def _distribution(values, target: float) -> dict:
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return {"median": math.nan, "p90": math.nan, "p99": math.nan, "max": math.nan, "within_target": math.nan}
    q = np.quantile(v, QUANTILES)
    return {
        "median": float(q[0]),
        "p90": float(q[1]),
        "p99": float(q[2]),
        "max": float(v.max()),
        "within_target": float(np.mean(v <= target)),
    }


def _summary(scenario: ToleranceScenario, run: CampaignRun, results: list, source: str, wall: float) -> dict:
    t = scenario.targets
    per_model = {}
    for kind in MODELS:
        force = [worst(r, kind, "force") for r in results]
        torque = [worst(r, kind, "torque") for r in results]
        both = [f <= t.force and m <= t.torque for f, m in zip(force, torque, strict=True)]
        per_model[kind] = {
            "worst_force": _distribution(force, t.force),
            "worst_torque": _distribution(torque, t.torque),
            "within_both_targets": float(np.mean(both)) if both else math.nan,
            "unloaded_force": _distribution([r[kind]["unloaded_force"] for r in results], t.force),
            "loaded_force": _distribution([r[kind]["loaded_force"] for r in results], t.force),
        }
    ab = scenario.station.as_built
    return {
        "experiment": EXPERIMENT,
        "title": "Tolerance analysis across as-built machines",
        "source": source,
        "scenario": {
            "machines": scenario.machines,
            "seed": scenario.seed,
            "tolerances": {
                "joint_centre_std": ab.joint_centre_std,
                "encoder_offset_std": ab.encoder_offset_std,
                "load_cell_offset_std": ab.load_cell_offset_std,
                "load_cell_gain_std": ab.load_cell_gain_std,
                "leg_mass_std": ab.leg_mass_std,
            },
            "calibration": dataclasses.asdict(scenario.calibration),
            "held_out": dataclasses.asdict(scenario.held_out),
            "targets": dataclasses.asdict(scenario.targets),
            "motion": dataclasses.asdict(scenario.motion),
        },
        "station": station_parameters(scenario.station),
        "models": per_model,
        "failed": [{"label": o.label, "error": o.error, "details": o.details} for o in run.failed],
        "completed": len(results),
        "headline": {
            "paper_within_force_target": per_model["paper"]["worst_force"]["within_target"],
            "extended_within_force_target": per_model["extended"]["worst_force"]["within_target"],
            "paper_within_both": per_model["paper"]["within_both_targets"],
            "extended_within_both": per_model["extended"]["within_both_targets"],
            "force_target": t.force,
            "torque_target": t.torque,
        },
        "engine": {"engine": run.engine, "workers": run.workers, "dashboard": run.dashboard},
        "timing": {
            "wall_time_s": wall,
            "campaign_wall_time_s": run.wall_time,
            "task_wall_time_s": float(sum(r["wall_time"] for r in results)),
            "simulated_time_s": float(sum(r["simulated_time"] for r in results)),
        },
    }


#: Columns of ``machines.csv``.
MACHINE_COLUMNS = ["index", "seed", "true_weight_N", "cylinder_mass_kg", "rod_mass_kg"] + [
    f"{kind}_{case}_{what}" for kind in MODELS for case in ("unloaded", "loaded") for what in ("force", "torque")
]


def machine_rows(results: list) -> list[list]:
    """``machines.csv``'s rows (one per completed machine)."""
    rows = []
    for r in sorted(results, key=lambda r: r["index"]):
        row = [r["index"], r["seed"], r["true_weight"], *r["leg_mass"]]
        for kind in MODELS:
            for case in ("unloaded", "loaded"):
                row += [r[kind][f"{case}_force"], r[kind][f"{case}_torque"]]
        rows.append(row)
    return rows


def _write(output_dir: Path, summary: dict, results: list) -> None:
    with OutputFolder(output_dir) as out:
        out.write_csv("machines.csv", MACHINE_COLUMNS, machine_rows(results))
        if results:
            out.save_figure("tolerance.png", _figure(summary, results))
        out.write_summary(summary, markdown)


def _figure(summary: dict, results: list):
    import matplotlib.pyplot as plt

    t = summary["scenario"]["targets"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, what, unit, target in ((axes[0], "force", "N", t["force"]), (axes[1], "torque", "N·m", t["torque"])):
        for kind, style in (("paper", "C3"), ("extended", "C0")):
            x = np.sort([worst(r, kind, what) for r in results])
            ax.step(x, np.arange(1, x.size + 1) / x.size, style, where="post", label=f"{kind} model")
        ax.axvline(target, color="k", ls="--", lw=0.8, label="target")
        ax.set_xlim(left=0.0)
        ax.set_xlabel(f"worst held-out {what} error of a machine ({unit})")
        ax.grid(True, alpha=0.3)
        ax.legend()
    axes[0].set_ylabel("fraction of machines")
    fig.suptitle(f"{len(results)} as-built machines: worst held-out pose, loaded or unloaded")
    fig.tight_layout()
    return fig


def markdown(summary: dict, figure_dir: str = "") -> str:
    """The campaign's section: the distribution per model, the fraction meeting the targets."""
    s = summary
    sc, tol, t = s["scenario"], s["scenario"]["tolerances"], s["scenario"]["targets"]
    rows = []
    for kind in MODELS:
        m = s["models"][kind]
        f, q = m["worst_force"], m["worst_torque"]
        rows.append(
            [
                kind,
                md.fixed(f["median"], 2),
                md.fixed(f["p90"], 2),
                md.fixed(f["p99"], 2),
                md.fixed(q["median"], 3),
                md.fixed(q["p90"], 3),
                md.fixed(q["p99"], 3),
                f"{100 * m['within_both_targets']:.0f} %",
            ]
        )
    failed = s["failed"]
    text = [
        f"{sc['machines']} as-built machines (seeds {sc['seed']} ... {sc['seed'] + sc['machines'] - 1}):"
        f" joint centres ±{tol['joint_centre_std'] * 1e3:g} mm, load-cell offsets ±{tol['load_cell_offset_std']:g} N"
        f" and gains ±{100 * tol['load_cell_gain_std']:g} %, legs' mass ±{100 * tol['leg_mass_std']:g} %"
        f" (standard deviations). Each: the n = {sc['calibration']['n_poses']} calibration, then"
        f" {sc['held_out']['poses']} held-out poses unloaded and with `{sc['held_out']['load']}` hung. A machine's"
        " figure is its worst held-out pose, loaded or unloaded.",
        "",
        md.table(
            [
                "model",
                "force median (N)",
                "90 %",
                "99 %",
                "torque median (N·m)",
                "90 %",
                "99 %",
                f"within {t['force']:g} N and {t['torque']:g} N·m",
            ],
            rows,
        ),
        "",
        f"With the paper's model {100 * s['headline']['paper_within_force_target']:.0f} % of the machines hold"
        f" {t['force']:g} N everywhere; with the extended model"
        f" {100 * s['headline']['extended_within_force_target']:.0f} %.",
    ]
    if failed:
        text += ["", f"**{len(failed)} machines failed** and are left out:"] + [
            f"- {f['label']}: {f['error']}" for f in failed
        ]
    text += [
        "",
        f"Ran on {s['engine']['engine']} ({s['engine']['workers']} workers) in"
        f" {s['timing']['campaign_wall_time_s']:.0f} s ({s['timing']['task_wall_time_s']:.0f} s of tasks).",
        "",
        md.figure(md.join_path(figure_dir, "tolerance.png"), "Worst held-out error per machine, by model"),
    ]
    return "\n".join(text)


def headline_rows(summary: dict) -> list[list[str]]:
    """Rows [quantity, paper, simulation] of the report's overview."""
    h = summary["headline"]
    return [
        [
            f"machines within {h['force_target']:g} N everywhere, paper → extended model",
            "not in the paper",
            f"{100 * h['paper_within_force_target']:.0f} % → {100 * h['extended_within_force_target']:.0f} %",
        ]
    ]

"""Writing an experiment's output folder whole, and what every summary records.

``OutputFolder`` writes into a hidden temporary folder beside the target and
renames it into place at the end, so an interrupted run never leaves a
half-written folder (an older one stays until the new one is complete).
"""

import csv
import dataclasses
import io
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from spft_drake.errors import SpftInputError
from spft_drake.fileio import atomic_write_text, json_text

#: Name of the machine-readable summary in every experiment folder.
SUMMARY_JSON = "summary.json"
#: Name of the human-readable summary in every experiment folder.
SUMMARY_MD = "summary.md"


def csv_text(header: list[str], rows) -> str:
    """CSV text with a header row; floats written with repr precision."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow([repr(float(v)) if isinstance(v, (float, np.floating)) else v for v in row])
    return buf.getvalue()


class OutputFolder:
    """An output folder written whole: files go to a temporary folder renamed into place on success.

    Use as a context manager; on an exception the temporary folder is removed
    and an existing folder at the target is left as it was.
    """

    def __init__(self, path: Path | str):
        self.final = Path(path)
        if self.final.exists() and not self.final.is_dir():
            raise SpftInputError("exists and is not a folder", path=self.final)
        try:
            self.final.parent.mkdir(parents=True, exist_ok=True)
            self.dir = Path(tempfile.mkdtemp(prefix=f".{self.final.name}.", suffix=".tmp", dir=self.final.parent))
        except OSError as e:
            raise SpftInputError(f"cannot write folder: {e.strerror}", path=self.final)
        # mkdtemp makes the folder private (0700); give it the mode a plain mkdir would.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(self.dir, 0o777 & ~umask)
        self.files: dict[str, Path] = {}

    def __enter__(self) -> "OutputFolder":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            shutil.rmtree(self.dir, ignore_errors=True)
            return
        self._commit()

    def path(self, name: str) -> Path:
        """Where a file of this name goes while the folder is being written."""
        return self.dir / name

    def write_text(self, name: str, text: str) -> Path:
        atomic_write_text(self.dir / name, text)
        self.files[name] = self.final / name
        return self.files[name]

    def write_json(self, name: str, data) -> Path:
        return self.write_text(name, json_text(data))

    def write_csv(self, name: str, header: list[str], rows) -> Path:
        return self.write_text(name, csv_text(header, rows))

    def write_summary(self, summary: dict, markdown) -> None:
        """Last of all: ``summary.json`` (listing every file, itself included) and ``summary.md``.

        ``markdown(summary)`` gives the experiment's Markdown section, kept in
        the summary too (``spft report`` gathers it from there).
        """
        summary["outputs"] = sorted([*self.files, SUMMARY_JSON, SUMMARY_MD])
        summary["markdown"] = markdown(summary)
        self.write_json(SUMMARY_JSON, summary)
        self.write_text(SUMMARY_MD, "# " + summary["title"] + "\n\n" + summary["markdown"] + "\n")

    def save_figure(self, name: str, fig, *, dpi: int = 110) -> Path:
        import matplotlib.pyplot as plt

        fig.savefig(self.dir / name, dpi=dpi)
        plt.close(fig)
        self.files[name] = self.final / name
        return self.files[name]

    def _commit(self) -> None:
        old = None
        try:
            if self.final.exists():
                old = Path(tempfile.mkdtemp(prefix=f".{self.final.name}.", suffix=".old", dir=self.final.parent))
                os.rmdir(old)
                os.replace(self.final, old)
            os.replace(self.dir, self.final)
        except OSError as e:
            if old is not None and old.exists() and not self.final.exists():
                os.replace(old, self.final)
            shutil.rmtree(self.dir, ignore_errors=True)
            raise SpftInputError(f"cannot write folder: {e.strerror}", path=self.final)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


# --------------------------------------------------------------------------- what every summary records


def station_parameters(scenario, *, hung: tuple[str, ...] = ()) -> dict:
    """The simulated platform's figures behind an experiment's numbers (SI units).

    Masses of the moving rigid system and the legs, the as-built errors, the
    sensor figures and the plant's step: what a reader needs to see why the
    numbers are what they are.

    Args:
        scenario: The station as calibrated (unloaded).
        hung: Payloads hung after calibration (the known load), recorded apart.
    """
    from spft_drake.multibody.model_data import load_multibody_data
    from spft_drake.stations.stewart_station import as_built_sensor_config, nominal_geometry, rigid_system_mass

    geometry = nominal_geometry(scenario)
    data = load_multibody_data()
    mass, barycenter = rigid_system_mass(scenario)
    legs = geometry.legs
    sensors = as_built_sensor_config(scenario)
    return {
        "platform_file": scenario.platform,
        "gravity": geometry.gravity,
        "fixtures": bool(scenario.fixtures),
        "payloads": {
            name: {"mass": data.payloads[name].mass, "barycenter": list(data.payloads[name].barycenter)}
            for name in scenario.payloads
        },
        "hung_payloads": {
            name: {"mass": data.payloads[name].mass, "barycenter": list(data.payloads[name].barycenter)}
            for name in hung
        },
        "rigid_system": {"mass": mass, "weight": mass * geometry.gravity, "barycenter": np.asarray(barycenter)},
        "platform": {"mass": geometry.platform.mass, "barycenter": geometry.platform.barycenter},
        "fixtures_body": {"mass": geometry.fixtures.mass, "barycenter": geometry.fixtures.barycenter},
        "legs": {
            "cylinder_mass": legs.cylinder_mass,
            "rod_mass": legs.rod_mass,
            "total_mass": 6 * (legs.cylinder_mass + legs.rod_mass),
            "cylinder_barycenter_from_base": legs.cylinder_barycenter_from_base,
            "rod_barycenter_from_platform": legs.rod_barycenter_from_platform,
        },
        "as_built": dataclasses.asdict(scenario.as_built),
        "sensors": {
            "sample_rate": sensors.sample_rate,
            "encoder_resolution": sensors.encoder_resolution,
            "encoder_noise_std": sensors.encoder_noise_std,
            "load_cell_noise_std": sensors.load_cell_noise_std,
            "load_cell_common_noise_std": sensors.load_cell_common_noise_std,
            "load_cell_offset": list(sensors.load_cell_offset),
            "load_cell_gain_error": list(sensors.load_cell_gain_error),
            "seed": sensors.seed,
        },
        "platform_joint_radius": float(np.mean(np.linalg.norm(geometry.A[:, :2], axis=1))),
        "plant_time_step": scenario.plant_config.time_step,
        "pd_gains": {"kp": data.leg.kp, "kd": data.leg.kd},
    }


def identification_summary(identification, scenario) -> dict:
    """The identified gravity model beside the true rigid system (and what the legs add)."""
    from spft_drake.stations.stewart_station import nominal_geometry, rigid_system_mass

    mass, barycenter = rigid_system_mass(scenario)
    g = nominal_geometry(scenario).gravity
    out = identification.to_dict()
    out["true_weight"] = mass * g
    out["true_barycenter"] = np.asarray(barycenter)
    out["weight_minus_true"] = identification.model.weight - mass * g
    return out

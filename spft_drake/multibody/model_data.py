"""Typed view of ``models/multibody.yaml``: the numbers only the multibody model needs.

Geometry and masses stay in ``models/reference_platform.yaml`` (read by
``spft_drake.core.geometry.load_platform``); this file adds shapes, inertias,
the leg actuators and payloads.
"""

import dataclasses
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load_typed

from spft_drake import MODELS_DIR

#: The multibody data shipped with the project.
MULTIBODY_DATA = MODELS_DIR / "multibody.yaml"


@dataclasses.dataclass
class LegData:
    """Leg shapes (m) and actuator figures (N/m, N·s/m, N)."""

    cylinder_length: float = 0.0
    cylinder_radius: float = 0.0
    rod_length: float = 0.0
    rod_radius: float = 0.0
    kp: float = 0.0
    kd: float = 0.0
    effort_limit: float = 0.0


@dataclasses.dataclass
class DiscData:
    """A solid disc (m)."""

    radius: float = 0.0
    thickness: float = 0.0


@dataclasses.dataclass
class BoxData:
    """A solid box (m)."""

    size: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])


@dataclasses.dataclass
class PayloadData:
    """A rigid payload welded to the platform: mass (kg), barycenter in P (m), box size (m)."""

    mass: float = 0.0
    barycenter: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    size: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])


@dataclasses.dataclass
class MultibodyData:
    """Everything in ``models/multibody.yaml``."""

    leg: LegData = dataclasses.field(default_factory=LegData)
    base: DiscData = dataclasses.field(default_factory=DiscData)
    platform: DiscData = dataclasses.field(default_factory=DiscData)
    fixtures: BoxData = dataclasses.field(default_factory=BoxData)
    payloads: dict[str, PayloadData] = dataclasses.field(default_factory=dict)


def load_multibody_data(path: Path | str = MULTIBODY_DATA) -> MultibodyData:
    """Load and check ``models/multibody.yaml`` (or a file laid out like it)."""
    data = yaml_load_typed(schema=MultibodyData, filename=str(path))
    leg = data.leg
    for name in ("cylinder_length", "cylinder_radius", "rod_length", "rod_radius", "kp", "effort_limit"):
        if not getattr(leg, name) > 0:
            raise ValueError(f"{path}: leg.{name} must be positive, got {getattr(leg, name)!r}")
    if leg.kd < 0:
        raise ValueError(f"{path}: leg.kd must be non-negative")
    for name, payload in data.payloads.items():
        if not payload.mass > 0 or len(payload.barycenter) != 3 or len(payload.size) != 3:
            raise ValueError(f"{path}: payload {name!r} needs mass > 0, a 3-vector barycenter and size")
        if not np.all(np.asarray(payload.size) > 0):
            raise ValueError(f"{path}: payload {name!r} size must be positive")
    return data

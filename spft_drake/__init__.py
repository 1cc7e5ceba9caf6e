"""spft_drake: a Stewart platform as a six-dimensional force/torque sensor.

Layers (docs/architecture.md, section Layers): ``spft_drake.core`` is the numeric core (plain
numpy/scipy), ``spft_drake.systems`` wraps it in Drake LeafSystems, and the
stations and diagram builders wire those to a plant or a machine.
"""

from pathlib import Path

__version__ = "0.1.0"

#: The repository root (the package is installed editable from it).
REPO_ROOT = Path(__file__).resolve().parents[1]
#: Folder of model data (geometry, masses, SDFormat).
MODELS_DIR = REPO_ROOT / "models"
#: Folder of scenario files.
DIAGRAMS_DIR = REPO_ROOT / "diagrams"

"""spft_drake: a Stewart platform as a six-dimensional force/torque sensor.

Layers (docs/architecture.md, section Layers): ``spft_drake.core`` is the numeric core (plain
numpy/scipy), ``spft_drake.systems`` wraps it in Drake LeafSystems, and the
stations and diagram builders wire those to a plant or a machine.

The shipped data (platform and multibody files, scenarios, LCM message
definitions) are package data: ``spft_drake.models``, ``spft_drake.diagrams``
and ``spft_drake.lcmtypes``, kept in the repository's ``models/``,
``diagrams/`` and ``lcmtypes/`` (pyproject.toml maps them), found through
``importlib.resources`` (``data_dir``).
"""

from importlib import resources
from pathlib import Path

__version__ = "0.1.0"

#: The folder above the package: the repository root in a checkout (only the fallback of ``data_dir`` uses it).
REPO_ROOT = Path(__file__).resolve().parents[1]


def data_dir(name: str) -> Path:
    """The folder of the shipped data ``name`` ("models", "diagrams" or "lcmtypes").

    Found through ``importlib.resources`` (package ``spft_drake.<name>``):
    inside the package in a wheel, the repository's folder in an editable
    install. A source checkout put on ``sys.path`` without installing
    (``PYTHONPATH=.``) keeps its own folder beside the package, and that one
    is taken when the import system has none, or another copy's (an editable
    install of another checkout in the same environment).
    """
    own = REPO_ROOT / name
    try:
        found = Path(str(resources.files(f"spft_drake.{name}")))
    except ModuleNotFoundError:
        return own
    package = Path(__file__).resolve().parent
    if package not in found.resolve().parents and (own / "__init__.py").is_file():
        return own
    return found


#: Folder of model data (geometry, masses, SDFormat).
MODELS_DIR = data_dir("models")
#: Folder of scenario files.
DIAGRAMS_DIR = data_dir("diagrams")

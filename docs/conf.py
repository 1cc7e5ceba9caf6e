"""Sphinx configuration of the spft_drake documentation (``make docs``)."""

import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS.parent))  # the package, importable without an install
sys.path.insert(0, str(DOCS / "_ext"))  # the local pydrake_system directive

project = "spft_drake"
author = "spft_drake developers"
copyright = "spft_drake developers"
release = "0.1.0"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "pydrake_system",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
exclude_patterns = ["_build"]
myst_enable_extensions = ["colon_fence", "dollarmath"]
myst_heading_anchors = 3

# Google-style docstrings; dataclass attributes as fields of their class, not as separate entries.
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True}
autodoc_mock_imports = []

html_theme = "alabaster"
html_static_path = ["_static"]
html_css_files = ["pydrake_system.css"]
html_title = "spft_drake"
html_theme_options = {"description": "A Stewart platform as a six-axis force/torque sensor, on Drake"}

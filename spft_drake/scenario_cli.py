"""``spft scenario list`` and ``spft scenario show``: the shipped scenario and platform files, to start from.

The scenarios (``diagrams/*.yaml``) and the platform, multibody and mating
files (``models/*.yaml``, ``models/examples/*.yaml``) are package data
(``spft_drake.data_dir``). ``list`` names them with the first line of each
one's header comment; ``show NAME`` prints one, or writes it with ``-o`` (never
over an existing file unless ``--force``). A copy's relative names
(``base: alignment.yaml``, ``platform: reference_platform.yaml``, ...) are
looked up beside it first, then among the shipped files
(``spft_drake.datafiles``), so it runs as it is from any folder.
"""

from __future__ import annotations

import sys
from pathlib import Path

from spft_drake import DIAGRAMS_DIR, MODELS_DIR
from spft_drake.errors import SpftInputError

#: The prefix of the shipped model files' names (``models/reference_platform.yaml``).
MODELS_PREFIX = "models/"


def shipped_files() -> dict[str, Path]:
    """Every shipped scenario (by file name) and model file (``models/...``), name -> path, in list order."""
    files = {p.name: p for p in sorted(DIAGRAMS_DIR.glob("*.yaml"))}
    for p in sorted([*MODELS_DIR.glob("*.yaml"), *MODELS_DIR.glob("examples/*.yaml")]):
        files[MODELS_PREFIX + p.relative_to(MODELS_DIR).as_posix()] = p
    return files


def _summary(path: Path) -> str:
    """The first line of the file's header comment (empty when it has none)."""
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            return line.lstrip("#").strip()
        if line.strip():
            break
    return ""


def _cmd_list(_args) -> int:
    files = shipped_files()
    width = max(len(name) for name in files)
    print(f"Shipped scenarios ({DIAGRAMS_DIR}):")
    for name, path in files.items():
        if name == next((n for n in files if n.startswith(MODELS_PREFIX)), None):
            print(f"\nShipped platform, multibody and mating files ({MODELS_DIR}):")
        print(f"  {name:<{width}}  {_summary(path)}")
    print("\n'spft scenario show NAME -o FILE' copies one to start from; its relative names are looked up")
    print("beside the copy first, then among these (e.g. 'base: alignment.yaml').")
    return 0


def shipped_file(name: str) -> Path:
    """The shipped file ``name`` (as ``spft scenario list`` gives it; a model file also without ``models/``).

    Raises:
        SpftInputError: listing the accepted names, when there is no such file.
    """
    files = shipped_files()
    for key in (name, MODELS_PREFIX + name):
        if key in files:
            return files[key]
    raise SpftInputError(f"no shipped file {name!r}; accepted: {', '.join(files)}", field="NAME")


def _cmd_show(args) -> int:
    from spft_drake.fileio import atomic_write_text

    text = shipped_file(args.name).read_text()
    if args.output is None:
        sys.stdout.write(text)
        return 0
    out = Path(args.output)
    if out.exists() and not args.force:
        raise SpftInputError(f"{out} exists; give --force to replace it", field="--output")
    if not out.parent.is_dir():
        raise SpftInputError(f"no such folder: {out.parent}", field="--output")
    atomic_write_text(out, text)
    print(f"wrote {out} (from {args.name})", file=sys.stderr)
    return 0


def _missing_scenario_command(_args) -> int:
    raise SpftInputError("name a scenario command: list or show", field="COMMAND")


def add_parsers(sub) -> None:
    """Add ``scenario list`` and ``scenario show`` to ``spft``'s subparsers (``sub``)."""
    p = sub.add_parser(
        "scenario",
        help="list the shipped scenario and platform files, or copy one out to start from",
        description=(
            "The scenarios (diagrams/) and the platform, multibody and mating files (models/) that come with"
            " spft_drake. A copy's relative names (base:, station.platform, calibration.file, mating, a"
            " platform file's multibody) are looked up beside the copy first, then among the shipped files."
        ),
    )
    p.set_defaults(func=_missing_scenario_command)
    cmds = p.add_subparsers(dest="scenario_command", metavar="COMMAND")
    q = cmds.add_parser("list", help="name the shipped files", description="Name the shipped files.")
    q.set_defaults(func=_cmd_list)
    q = cmds.add_parser(
        "show",
        help="print a shipped file, or write it with -o",
        description="Print a shipped scenario or platform file, or write it to FILE to start from.",
    )
    q.add_argument("name", metavar="NAME", help="as 'spft scenario list' names it, e.g. alignment.yaml")
    q.add_argument("-o", "--output", metavar="FILE", help="file to write (default: print on stdout)")
    q.add_argument("--force", action="store_true", help="replace FILE when it exists")
    q.set_defaults(func=_cmd_show)

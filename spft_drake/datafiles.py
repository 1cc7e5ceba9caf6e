"""Where a file named by another is: beside the file that names it first, then among the shipped ones.

A scenario's relative names (``base``, ``station.platform``, ``station.mating``,
``calibration.file``, ...) and a platform file's ``multibody`` are looked up in
the naming file's own folder (then those of the files it is laid over), and
then in the shipped folder for that kind of file (``spft_drake.MODELS_DIR`` or
``DIAGRAMS_DIR``): a user's scenario in a folder of their own can build on the
shipped ones, and a file of theirs beside it wins over a shipped one of the
same name.
"""

from __future__ import annotations

from pathlib import Path

from spft_drake.errors import SpftInputError


def search_folders(folders, shipped) -> list[Path]:
    """``folders`` then ``shipped`` (a folder or several), each once (by its resolved path), in that order."""
    shipped = [shipped] if isinstance(shipped, (str, Path)) else list(shipped)
    out, seen = [], set()
    for folder in (*folders, *shipped):
        key = Path(folder).resolve()
        if key not in seen:
            seen.add(key)
            out.append(Path(folder))
    return out


def find_data_file(name: str | Path, folders, shipped, *, what: str, path=None, field=None) -> Path:
    """The file ``name``: itself when absolute, else the first ``folder / name`` that is a file.

    Args:
        name: The name as the naming file gives it.
        folders: The naming file's folder(s), looked in first, in order.
        shipped: The shipped folder (or folders) for this kind of file, looked in last.
        what: What the file is, for the message (e.g. "platform file").
        path, field: The naming file and its field, for the message.

    Raises:
        SpftInputError: naming ``path`` and ``field``, and every folder looked in.
    """
    target = Path(name)
    if target.is_absolute():
        if target.is_file():
            return target
        raise SpftInputError(f"no such {what}: {target}", path=path, field=field)
    places = search_folders(folders, shipped)
    for folder in places:
        if (folder / target).is_file():
            return folder / target
    looked = ", ".join(str(p) for p in places)
    raise SpftInputError(f"no such {what}: {name} (looked in {looked})", path=path, field=field)


def beside(name: str, folders, shipped, *, what: str, path=None, field=None, required: bool = True) -> str:
    """``name`` as a scenario should keep it: absolute when found outside ``shipped``, else unchanged.

    A relative name that resolves to the shipped file stays as written (so a
    shipped scenario reads the same everywhere); one found in ``folders``
    becomes that file's absolute path, which later lookups take as it is.
    Empty stays empty, and so does a name found nowhere unless ``required``
    (a file the run may not read: the check that needs it says so then).

    Raises:
        SpftInputError: as ``find_data_file`` when the file is nowhere and ``required``.
    """
    if not name or Path(name).is_absolute():
        return name
    try:
        found = find_data_file(name, folders, shipped, what=what, path=path, field=field)
    except SpftInputError:
        if required:
            raise
        return name
    if found.resolve() == (Path(shipped) / name).resolve():
        return name
    return str(found.resolve())

"""Accepted ranges of scenario fields, declared beside the fields, and one walker that checks them.

Every number of a scenario is a dataclass field declared with ``number``,
``integer``, ``vector`` or ``choice`` (or listed in ``FOREIGN_SPECS`` for
Drake's own config structs), so its accepted range is data, not a check
scattered through the builders. ``check_tree`` walks a loaded scenario and
returns every violation as ``(dotted field, message)``; the scenario loaders
turn the first into an ``SpftInputError`` naming the file, the field, the
value and the range. ``numeric_leaves`` walks the schema itself (the test of
``tests/test_scenario_schema.py`` derives its invalid values from it, so a
new field is covered without editing the test).

A field's spec checks its own value only. Rules that tie fields together
(a watchdog age of at least one status period, a pose inside the platform's
workspace) stay in the scenario's ``validate()``, which runs after this walk.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass

_KEY = "spft_spec"


@dataclass(frozen=True)
class Spec:
    """What a field accepts.

    Attributes:
        lo, hi: Bounds (inclusive unless ``lo_open`` / ``hi_open``).
        integer: An integer (no bool).
        length: For a list: its exact length, or a tuple of accepted lengths (None: any).
        min_length: For a list: at least this many items.
        choices: For a string (or a list of strings): the accepted names.
        optional: None is accepted too.
        unit: Shown with the range, e.g. "s".
        many: A list (of any length unless ``length`` / ``min_length`` say).
    """

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False
    length: int | tuple[int, ...] | None = None
    min_length: int = 0
    choices: tuple[str, ...] | None = None
    optional: bool = False
    unit: str = ""
    many: bool = False

    @property
    def is_list(self) -> bool:
        return self.many or self.length is not None or self.min_length > 0

    @property
    def lengths(self) -> tuple[int, ...] | None:
        if self.length is None:
            return None
        return self.length if isinstance(self.length, tuple) else (self.length,)

    def describe(self) -> str:
        """The accepted range in words, e.g. ``a finite number in (0, 1] s``."""
        if self.choices is not None:
            what = f"one of {', '.join(self.choices) or '(none)'}"
        else:
            kind = "an integer" if self.integer else "a finite number"
            lo = "-inf" if self.lo == -math.inf else f"{self.lo:g}"
            hi = "inf" if self.hi == math.inf else f"{self.hi:g}"
            left = "(" if self.lo_open or self.lo == -math.inf else "["
            right = ")" if self.hi_open or self.hi == math.inf else "]"
            bounds = f"{left}{lo}, {hi}{right}"
            what = kind if bounds == "(-inf, inf)" else f"{kind} in {bounds}"
            if self.unit:
                what += f" {self.unit}"
        if self.lengths is not None:
            what = f"{' or '.join(str(n) for n in self.lengths)} items, each {what}"
        elif self.min_length:
            what = f"at least {self.min_length} items, each {what}"
        return what + (", or null" if self.optional else "")

    def check(self, value) -> str | None:
        """None when accepted, else what is wrong (value and accepted range)."""
        if value is None and self.optional:
            return None
        if self.is_list:
            if not isinstance(value, (list, tuple)):
                return f"{value!r} is not a list: expected {self.describe()}"
            if self.lengths is not None and len(value) not in self.lengths:
                return f"{_show(value)} has {len(value)} items: expected {self.describe()}"
            if len(value) < self.min_length:
                return f"{_show(value)} has {len(value)} items: expected {self.describe()}"
            for i, item in enumerate(value):
                if self._bad_item(item):
                    return f"item {i} of {_show(value)} is {item!r}: expected {self.describe()}"
            return None
        if self._bad_item(value):
            return f"{_show(value)} is outside the accepted range: {self.describe()}"
        return None

    def _bad_item(self, value) -> bool:
        if self.choices is not None:
            return not isinstance(value, str) or value not in self.choices
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return True
        if self.integer and not isinstance(value, int):
            return True
        if not math.isfinite(value):
            return True
        below = value <= self.lo if self.lo_open else value < self.lo
        above = value >= self.hi if self.hi_open else value > self.hi
        return below or above

    def invalid_examples(self) -> list:
        """Values this spec refuses (for the schema test): beyond each finite bound, NaN, a wrong length."""
        if self.choices is not None:
            bad = "no_such_name"
            return [[bad]] if self.is_list else [bad]
        items = [math.nan]
        if self.lo != -math.inf:
            items.append(
                self.lo if self.lo_open else (self.lo - 1 if self.integer else self.lo - max(1.0, abs(self.lo)))
            )
        if self.hi != math.inf:
            items.append(
                self.hi if self.hi_open else (self.hi + 1 if self.integer else self.hi + max(1.0, abs(self.hi)))
            )
        if self.integer:
            items.append(0.5 + (0 if self.lo == -math.inf else self.lo))
        if not self.is_list:
            return items
        n = max(self.lengths) if self.lengths is not None else max(self.min_length, 1)
        good = self._good_item()
        examples = [[item] + [good] * (n - 1) for item in items]
        if self.lengths is not None:
            examples.append([good] * (n + 1))
            if n - 1 not in self.lengths and n > 1:
                examples.append([good] * (n - 1))
        elif self.min_length:
            examples.append([good] * (self.min_length - 1))
        return examples

    def _good_item(self):
        lo, hi = self.lo, self.hi
        if lo <= 0 <= hi and not (lo == 0 and self.lo_open) and not (hi == 0 and self.hi_open):
            return 0
        if lo != -math.inf and hi != math.inf:
            return (lo + hi) / 2 if not self.integer else int(math.ceil((lo + hi) / 2))
        return lo + 1 if lo != -math.inf else hi - 1


def _show(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _field(default=dataclasses.MISSING, default_factory=dataclasses.MISSING, **spec) -> dataclasses.Field:
    return dataclasses.field(default=default, default_factory=default_factory, metadata={_KEY: Spec(**spec)})


def number(default, *, gt=None, ge=None, lt=None, le=None, unit="", optional=False) -> dataclasses.Field:
    """A float field; give at most one lower (``gt``/``ge``) and one upper (``lt``/``le``) bound."""
    return _field(default, **_bounds(gt, ge, lt, le), unit=unit, optional=optional)


def integer(default, *, ge=None, le=None, gt=None, lt=None, optional=False) -> dataclasses.Field:
    """An int field (``optional``: None is accepted too)."""
    return _field(default, **_bounds(gt, ge, lt, le), integer=True, optional=optional)


def vector(
    default, *, length=None, min_length=0, gt=None, ge=None, lt=None, le=None, unit="", frozen=False
) -> dataclasses.Field:
    """A list of floats (``length`` items exactly, or at least ``min_length``); ``frozen``: a tuple default."""
    items = list(default)
    if frozen:
        return _field(
            tuple(items), length=length, min_length=min_length, many=True, **_bounds(gt, ge, lt, le), unit=unit
        )
    return _field(
        default_factory=lambda: list(items),
        length=length,
        min_length=min_length,
        many=True,
        **_bounds(gt, ge, lt, le),
        unit=unit,
    )


def choice(default, choices, *, many=False) -> dataclasses.Field:
    """A name among ``choices`` (``many``: a list of such names)."""
    if many:
        items = list(default)
        return _field(default_factory=lambda: list(items), choices=tuple(choices), many=True)
    return _field(default, choices=tuple(choices))


def _bounds(gt, ge, lt, le) -> dict:
    out = {}
    if gt is not None:
        out.update(lo=float(gt), lo_open=True)
    elif ge is not None:
        out.update(lo=float(ge))
    if lt is not None:
        out.update(hi=float(lt), hi_open=True)
    elif le is not None:
        out.update(hi=float(le))
    return out


def spec_of(field: dataclasses.Field) -> Spec | None:
    return field.metadata.get(_KEY)


def _foreign_specs() -> dict:
    # Drake's own config structs (not dataclasses): their accepted ranges, here.
    from pydrake.multibody.plant import MultibodyPlantConfig

    return {
        MultibodyPlantConfig: {
            # The station's ball constraints need a discrete SAP plant (docs/drake.md);
            # it is stable at 1-5 ms, and the sensors sample at 1 ms.
            "time_step": Spec(lo=0.0, lo_open=True, hi=0.01, unit="s"),
            "penetration_allowance": Spec(lo=0.0, lo_open=True, hi=1.0, unit="m"),
            "stiction_tolerance": Spec(lo=0.0, lo_open=True, hi=1.0, unit="m/s"),
            "sap_near_rigid_threshold": Spec(lo=0.0, hi=1.0),
            "discrete_contact_approximation": Spec(choices=("sap",)),
            "contact_model": Spec(choices=("point", "hydroelastic", "hydroelastic_with_fallback")),
            "contact_surface_representation": Spec(choices=("triangle", "polygon")),
        },
    }


_FOREIGN: dict | None = None


def foreign_specs() -> dict:
    """Specs of Drake config structs' fields: type -> {field name: Spec}."""
    global _FOREIGN
    if _FOREIGN is None:
        _FOREIGN = _foreign_specs()
    return _FOREIGN


def _children(obj_or_type):
    """(name, declared type, Spec or None) of each field of a dataclass or Drake config struct."""
    cls = obj_or_type if isinstance(obj_or_type, type) else type(obj_or_type)
    if dataclasses.is_dataclass(cls):
        hints = typing.get_type_hints(cls)
        return [(f.name, hints[f.name], spec_of(f)) for f in dataclasses.fields(cls)]
    specs = foreign_specs().get(cls, {})
    return [(f.name, f.type, specs.get(f.name)) for f in getattr(cls, "__fields__", ())]


def _is_struct(t) -> bool:
    return isinstance(t, type) and (dataclasses.is_dataclass(t) or hasattr(t, "__fields__"))


def _dict_value_type(t):
    if typing.get_origin(t) is dict:
        return typing.get_args(t)[1]
    return None


def _list_item_type(t):
    if typing.get_origin(t) is list:
        return typing.get_args(t)[0]
    return None


def check_tree(obj, prefix: str = "") -> list[tuple[str, str]]:
    """Every field whose value its Spec refuses, as (dotted field, message), depth first."""
    problems = []
    for name, t, spec in _children(obj):
        value = getattr(obj, name)
        path = f"{prefix}{name}"
        if spec is not None:
            message = spec.check(value)
            if message is not None:
                problems.append((path, message))
                continue
        if _is_struct(t) and value is not None:
            problems += check_tree(value, path + ".")
        elif _is_struct(_dict_value_type(t)) and isinstance(value, dict):
            for key, item in value.items():
                problems += check_tree(item, f"{path}.{key}.")
        elif _is_struct(_list_item_type(t)) and isinstance(value, list):
            for i, item in enumerate(value):
                problems += check_tree(item, f"{path}[{i}].")
    return problems


_LOADED: dict = {}


def file_stamp(path) -> tuple:
    """(name, modification time, size) of a file: a cache key that changes when the file does."""
    import os

    try:
        st = os.stat(path)
        return (str(path), st.st_mtime_ns, st.st_size)
    except (OSError, TypeError, ValueError):
        return (str(path), None, None)


def load_cached(files, build):
    """``build()`` (a scenario parsed from ``files``), kept by the files' stamps; a deep copy.

    Parsing YAML into a typed scenario costs ~10 ms a file (Drake parses in
    Python); a command line, a test or a campaign loads the same files again
    and again with different overrides, so the files' part is parsed once.
    """
    import copy

    key = tuple(file_stamp(f) for f in files)
    if key not in _LOADED:
        if len(_LOADED) >= 32:
            _LOADED.pop(next(iter(_LOADED)))
        _LOADED[key] = build()
    return copy.deepcopy(_LOADED[key])


def load_typed_file(schema, path, defaults, what: str, child: str | None = None):
    """``yaml_load_typed`` of one file (its ``child`` key, if given) over ``defaults``; SpftInputError naming the
    file when it fails."""
    from pathlib import Path

    from pydrake.common.yaml import yaml_load_typed

    from spft_drake.errors import SpftInputError

    path = Path(path)
    if not path.is_file():
        raise SpftInputError("cannot read file: no such file", path=path)
    try:
        if child is not None:
            return yaml_load_typed(schema=schema, filename=str(path), defaults=defaults, child_name=child)
        return yaml_load_typed(schema=schema, filename=str(path), defaults=defaults)
    except Exception as e:  # yaml_load_typed raises RuntimeError, KeyError, ValueError ...
        raise SpftInputError(f"not a valid {what}: {' '.join(str(e).split()) or type(e).__name__}", path=path)


def load_checked_file(schema, path, what: str, *, overrides: str | None = None, child: str | None = None, layers=()):
    """(``schema`` loaded from ``path`` (its ``child`` key, if given) over its defaults, each file of ``layers``
    laid over it (e.g. a machine-link file), YAML ``overrides`` on top, every field checked against its range;
    where it came from, for messages). SpftInputError names the file (or ``<overrides>``) and the field."""
    from pydrake.common.yaml import yaml_load_typed

    from spft_drake.errors import SpftInputError

    scenario = load_typed_file(schema, path, schema(), what, child)
    for layer in layers:
        scenario = load_typed_file(schema, layer, scenario, what)
    if overrides:
        try:
            scenario = yaml_load_typed(schema=schema, data=overrides, defaults=scenario)
        except Exception as e:
            raise SpftInputError(f"not a valid {what}: {one_line(e)}", path="<overrides>")
    where = " with ".join([str(path), *map(str, layers)] + (["overrides"] if overrides else []))
    raise_first_problem(scenario, path=where)
    return scenario, where


def raise_first_problem(obj, *, path=None, prefix: str = "") -> None:
    """Raise ``SpftInputError`` (file, dotted field, value, accepted range) for the first field its Spec refuses."""
    from spft_drake.errors import SpftInputError

    for field, message in check_tree(obj, prefix):
        raise SpftInputError(message, path=path, field=field)


def _is_numeric(t) -> bool:
    args = typing.get_args(t)
    if t in (int, float):
        return True
    if typing.get_origin(t) in (list, tuple):
        return any(a in (int, float) for a in args)
    if args and type(None) in args:  # float | None
        return any(_is_numeric(a) for a in args if a is not type(None))
    return False


def numeric_leaves(cls, prefix: str = "") -> list[tuple[str, object, Spec | None]]:
    """(dotted field, declared type, Spec) of every number, list of numbers and named choice in a schema.

    Dicts of structs (e.g. a payload table) are not walked: their keys are data.
    """
    out = []
    for name, t, spec in _children(cls):
        path = f"{prefix}{name}"
        if _is_struct(t):
            out += numeric_leaves(t, path + ".")
        elif _is_numeric(t) or (spec is not None and spec.choices is not None):
            out.append((path, t, spec))
    return out


def one_line(e: Exception) -> str:
    """An exception's message on one line (for an input error naming what failed to parse)."""
    return " ".join(str(e).split()) or type(e).__name__

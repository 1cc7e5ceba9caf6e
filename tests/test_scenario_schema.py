"""Every invalid scenario value: one clear line and exit 2, never a traceback (issue 18).

The test walks each scenario's schema (``spft_drake.schema.numeric_leaves``)
and derives its invalid values from the ranges the dataclasses declare: a
value beyond each bound, a NaN, a wrong length for a list, an unknown name.
A new field is covered without editing this test; a new number without a
declared range fails ``test_every_number_declares_its_range``.
"""

import math

import pytest

from spft_drake import DIAGRAMS_DIR
from spft_drake.alignment.scenario import AlignmentScenario
from spft_drake.cli import main
from spft_drake.errors import SpftInputError
from spft_drake.experiments.gravity_models import GravityModelsScenario
from spft_drake.experiments.kinematics import KinematicsScenario
from spft_drake.experiments.scenario import KnownLoadScenario, PoseCountScenario, PrecisionMapScenario
from spft_drake.experiments.tolerance import ToleranceScenario
from spft_drake.schema import Spec, numeric_leaves
from spft_drake.stations.machine import load_scenario
from spft_drake.stations.scenario import StationScenario

#: Scenario file -> (schema, the spft command before the file, arguments after it).
COMMANDS = {
    "alignment.yaml": (AlignmentScenario, ["simulate"], ["--no-replay"]),
    "experiment_known_load.yaml": (KnownLoadScenario, ["experiment", "known-load"], ["--quick"]),
    "experiment_pose_count.yaml": (PoseCountScenario, ["experiment", "pose-count"], ["--quick"]),
    "experiment_precision_map.yaml": (PrecisionMapScenario, ["experiment", "precision-map"], ["--quick"]),
    "experiment_gravity_models.yaml": (GravityModelsScenario, ["experiment", "gravity-models"], ["--quick"]),
    "experiment_kinematics.yaml": (KinematicsScenario, ["experiment", "kinematics"], ["--quick"]),
    "experiment_tolerance.yaml": (ToleranceScenario, ["experiment", "tolerance"], ["--quick", "--serial"]),
}


def _yaml(value) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(_yaml(v) for v in value) + "]"
    if isinstance(value, float) and math.isnan(value):
        return ".nan"
    if isinstance(value, str):
        return value
    return repr(value)


def _override(dotted: str, value) -> str:
    text = _yaml(value)
    for part in reversed(dotted.split(".")):
        text = f"{{{part}: {text}}}"
    return text[1:-1]


def _cases(schema):
    for field, _, spec in numeric_leaves(schema):
        if spec is None:
            continue
        for value in spec.invalid_examples():
            yield pytest.param(field, value, id=f"{field}={_yaml(value)}")


@pytest.mark.parametrize("schema", [AlignmentScenario, StationScenario, *(c[0] for c in COMMANDS.values())])
def test_every_number_declares_its_range(schema):
    missing = [field for field, _, spec in numeric_leaves(schema) if spec is None]
    assert not missing, f"declare a range (spft_drake.schema.number/integer/vector/choice) for: {missing}"
    assert len(numeric_leaves(schema)) >= 20


def test_invalid_examples_are_refused_by_their_own_spec():
    # The examples the walk tries are outside what each spec accepts (and a value inside is accepted).
    spec = Spec(lo=0.0, lo_open=True, hi=2.0, length=3)
    assert spec.check([1.0, 1.0, 1.0]) is None
    for value in spec.invalid_examples():
        assert spec.check(value) is not None, value
    assert {len(v) for v in spec.invalid_examples()} == {2, 3, 4}


def _run_cli(capsys, tmp_path, name, field, value):
    schema, command, extra = COMMANDS[name]
    out = tmp_path / "out"
    argv = [*command, str(DIAGRAMS_DIR / name), "-o", str(out), *extra, "--set", _override(field, value)]
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, (argv, err)
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert field.split(".")[-1] in lines[0], lines[0]
    assert not out.exists(), "nothing is written for bad input"
    return lines[0]


@pytest.mark.parametrize("field, value", list(_cases(AlignmentScenario)))
def test_alignment_scenario_walk(capsys, tmp_path, field, value):
    line = _run_cli(capsys, tmp_path, "alignment.yaml", field, value)
    # The file (with overrides) and the dotted field are named.
    assert "alignment.yaml" in line or "overrides" in line


@pytest.mark.parametrize("field, value", list(_cases(StationScenario)))
def test_station_scenario_walk(field, value):
    # station.yaml is the base of every other scenario; its loader checks it the same way.
    with pytest.raises(SpftInputError) as e:
        load_scenario(DIAGRAMS_DIR / "station.yaml", overrides=_override(field, value))
    assert field.split(".")[-1] in str(e.value)
    assert "\n" not in str(e.value)


def _experiment_cases():
    for name in COMMANDS:
        if name == "alignment.yaml":
            continue
        schema = COMMANDS[name][0]
        for field, _, spec in numeric_leaves(schema):
            # The station part is the same dataclass and the same check as above: one value each here.
            examples = spec.invalid_examples()[:1] if field.startswith("station.") else spec.invalid_examples()
            for value in examples:
                yield pytest.param(name, field, value, id=f"{name}:{field}={_yaml(value)}")


@pytest.mark.parametrize("name, field, value", list(_experiment_cases()))
def test_experiment_scenario_walk(capsys, tmp_path, name, field, value):
    line = _run_cli(capsys, tmp_path, name, field, value)
    # The scenario file is named (or the --set text, when Drake's parser refused the value's type).
    assert name in line or "<--set>" in line, line


@pytest.mark.parametrize(
    "overrides, field, words",
    [
        # Beyond the platform's workspace, though within the field's own +-1 range.
        ("station: {initial_pose_offset: [0, 0, 0.2, 0, 0, 0]}", "station.initial_pose_offset", "workspace"),
        ("target_pose_offset: [0, 0, 0, 0.2, 0, 0]", "target_pose_offset", "workspace"),
        ("station: {payloads: [no_such_payload]}", "station.payloads", "unknown payload"),
        ("station: {platform: no_such_platform.yaml}", "station.platform", "no such platform file"),
        ("controller: {period: 0.001, command_period: 0.005}", "controller.command_period", "exceeds"),
        ("calibration: {run: false, file: no_such_calibration.yaml}", "calibration.file", "no such"),
    ],
)
def test_rules_that_depend_on_the_platform_or_other_fields(capsys, tmp_path, overrides, field, words):
    out = tmp_path / "out"
    code = main(["simulate", str(DIAGRAMS_DIR / "alignment.yaml"), "-o", str(out), "--set", overrides])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err and not out.exists()
    assert f"field '{field}'" in err and words in err, err

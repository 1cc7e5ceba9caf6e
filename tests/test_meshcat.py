"""Meshcat: the station drawn, wrench arrows, a self-contained HTML recording."""

import base64
import re

import numpy as np
import pytest
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from spft_drake.core.kinematics import inverse_kinematics, rotation_matrix
from spft_drake.stations import MakeStewartStation, load_scenario
from spft_drake.stations.stewart_station import nominal_geometry
from spft_drake.visualization.meshcat_wrench import add_wrench_arrow, arrow_placement, write_recording_html


def _commands(html: str) -> list[bytes]:
    """The msgpack commands a StaticHtml file replays (base64 data URLs)."""
    return [base64.b64decode(b) for b in re.findall(r'fetch\("data:application/octet-binary;base64,([^"]+)"\)', html)]


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    meshcat = Meshcat()
    scenario = load_scenario(overrides="fixtures: true\npayloads: [off_axis_component]\n")
    builder = DiagramBuilder()
    station = builder.AddSystem(MakeStewartStation(scenario, meshcat=meshcat))
    # A stand-in for an estimate: any wrench source can be drawn.
    estimate = builder.AddSystem(ConstantVectorSource([0.0, 0.0, -200.0, 10.0, 5.0, 0.0]))
    add_wrench_arrow(
        builder,
        meshcat,
        estimate.get_output_port(),
        station.GetOutputPort("platform_pose_true"),
        name="estimate",
        rgba=(0.1, 0.3, 0.9, 1.0),
    )
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    station_context = station.GetMyMutableContextFromRoot(context)
    geometry = nominal_geometry(scenario)
    station.GetInputPort("limb_length_command").FixValue(
        station_context, inverse_kinematics(geometry, geometry.home_pose)
    )
    station.GetInputPort("external_wrench").FixValue(station_context, [50.0, -30.0, -100.0, 0, 0, 0, 0.3, 0.1, 0.2])
    meshcat.StartRecording()
    Simulator(diagram, context).AdvanceTo(0.25)
    path = write_recording_html(meshcat, tmp_path_factory.mktemp("meshcat") / "station.html")
    return path, _commands(path.read_text())


def test_html_is_written_and_self_contained(recording):
    path, commands = recording
    html = path.read_text()
    assert path.stat().st_size > 100_000  # three.js and the scene are inlined
    # Nothing is fetched from the network: scripts are inline, data are data: URLs.
    assert not re.search(r'<script[^>]+src="https?:', html)
    assert not re.search(r'fetch\("https?:', html)
    assert len(commands) > 20


def test_html_holds_the_model_geometry(recording):
    _, commands = recording
    objects = [c for c in commands if b"set_object" in c]
    names = b"\n".join(objects)
    for part in (
        [b"platform", b"base", b"fixtures", b"payload_off_axis_component"]
        + [f"cylinder_{i}".encode() for i in range(1, 7)]
        + [f"rod_{i}".encode() for i in range(1, 7)]
    ):
        assert part in names, part
    # Both arrows were set up (shaft and head each).
    assert names.count(b"/wrenches/external_wrench_true/") >= 2 and names.count(b"/wrenches/estimate/") >= 2


def test_html_animates_bodies_and_arrows(recording):
    _, commands = recording
    animations = [c for c in commands if b"set_animation" in c]
    assert animations
    animation = b"".join(animations)
    assert b"/wrenches/external_wrench_true" in animation and b"/wrenches/estimate" in animation
    assert b"scale" in animation  # arrow length follows |F|
    assert b"rod_1" in animation  # bodies move in the replay


def test_arrow_sits_on_the_line_of_action():
    F, p = np.array([30.0, -40.0, 10.0]), np.array([0.1, 0.2, 0.05])
    q = np.array([0.01, -0.02, 0.7, 0.05, -0.03, 0.02])
    R = rotation_matrix(q[3:])
    tail, direction, length = arrow_placement(np.concatenate([F, np.cross(p, F)]), q, 100.0)
    assert length == pytest.approx(np.linalg.norm(F) / 100.0)
    np.testing.assert_allclose(direction, R @ F / np.linalg.norm(F), atol=1e-12)
    # The tip lies on the line of action through the point of application (in B).
    tip = tail + length * direction
    assert np.linalg.norm(np.cross(tip - (q[:3] + R @ p), R @ F)) < 1e-12
    assert arrow_placement(np.zeros(6), q, 100.0) is None


def test_arrow_system_draws_when_initialised():
    meshcat = Meshcat()
    builder = DiagramBuilder()
    wrench = builder.AddSystem(ConstantVectorSource([30.0, -40.0, 0.0, 0.0, 0.0, 1.0]))
    pose = builder.AddSystem(ConstantVectorSource([0.0, 0.0, 0.7, 0.0, 0.0, 0.0]))
    arrow = add_wrench_arrow(builder, meshcat, wrench.get_output_port(), pose.get_output_port(), name="t")
    assert arrow.get_name() == "wrench_arrow_t"
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    assert meshcat.HasPath("/wrenches/t/shaft/geometry") and meshcat.HasPath("/wrenches/t/head/geometry")

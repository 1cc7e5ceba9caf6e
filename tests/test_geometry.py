"""The platform model file: loading, the home pose, and bad files."""

import numpy as np
import pytest
import yaml

from spft_drake.core.geometry import REFERENCE_PLATFORM, load_platform
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.errors import SpftInputError


def test_reference_platform_fits_the_paper(geometry):
    # Table 1: +-50 mm and +-5 deg; the paper's weights (section 4.2).
    np.testing.assert_allclose(geometry.workspace.translation, 0.05)
    np.testing.assert_allclose(geometry.workspace.rotation, np.radians(5))
    assert geometry.platform.mass * geometry.gravity == pytest.approx(773.16, abs=0.01)
    total = (geometry.platform.mass + geometry.fixtures.mass) * geometry.gravity
    assert total == pytest.approx(1912.09, abs=0.01)
    # The 1.5 m x 1.5 m x 1 m envelope.
    assert np.abs(geometry.B[:, :2]).max() < 0.75 and geometry.nominal_height < 1.0


def test_every_workspace_corner_is_inside_the_stroke(geometry):
    lo, hi = geometry.pose_bounds()
    corners = np.array([[lo[j] if (k >> j) & 1 else hi[j] for j in range(6)] for k in range(64)])
    lengths = inverse_kinematics(geometry, corners)
    assert lengths.min() > geometry.stroke.min_length and lengths.max() < geometry.stroke.max_length


def test_in_workspace(geometry):
    q = geometry.home_pose
    assert geometry.in_workspace(q)
    assert not geometry.in_workspace(q + [0.051, 0, 0, 0, 0, 0])
    assert not geometry.in_workspace(q + [0, 0, 0, 0, np.radians(5.1), 0])


def _write_variant(tmp_path, edit):
    data = yaml.safe_load(REFERENCE_PLATFORM.read_text())
    edit(data)
    path = tmp_path / "platform.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(
    "edit, field",
    [
        (lambda d: d.pop("base_joints"), "base_joints"),
        (lambda d: d.__setitem__("platform_joints", [[0, 0, 0]] * 5), "platform_joints"),
        (lambda d: d.__setitem__("nominal_height", -1), "nominal_height"),
        (lambda d: d.__setitem__("nominal_height", "tall"), "nominal_height"),
        (lambda d: d["stroke"].__setitem__("max_length", 0.6), "stroke.max_length"),
        (lambda d: d["stroke"].__setitem__("min_length", 0.9), "stroke"),  # home pose outside the stroke
        (lambda d: d["workspace"].__setitem__("rotation_deg", [5, 5, 90]), "workspace.rotation_deg"),
        (lambda d: d["platform"].__setitem__("mass", float("nan")), "platform.mass"),
        (lambda d: d["legs"].pop("rod_mass"), "legs.rod_mass"),
    ],
)
def test_bad_model_files_name_file_and_field(tmp_path, edit, field):
    path = _write_variant(tmp_path, edit)
    with pytest.raises(SpftInputError) as e:
        load_platform(path)
    assert e.value.field == field
    assert str(path) in str(e.value)


def test_unparseable_or_missing_model_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n")
    with pytest.raises(SpftInputError, match="not valid YAML"):
        load_platform(bad)
    with pytest.raises(SpftInputError, match="cannot read"):
        load_platform(tmp_path / "missing.yaml")

"""Generate the SDFormat model of the Stewart platform from the project's data files.

One source of truth: joint centres, nominal height, stroke and masses come
from ``models/reference_platform.yaml`` (``load_platform``), shapes, inertias,
actuators and payloads from ``models/multibody.yaml``. This module writes

- ``models/stewart_platform.sdf``: base welded to the world; the moving
  platform (frame P) as a free body; six legs, each a lower cylinder on a
  universal joint at B_i, a PD-actuated prismatic joint and a piston rod whose
  frame origin is the platform joint centre A_i, closed at the platform by a
  ``drake:ball_constraint``;
- ``models/fixtures.sdf`` and ``models/payload_<name>.sdf``: rigid bodies whose
  frame is P, for the station to weld to the platform;
- ``models/package.xml`` (package ``spft_drake_models``).

Conventions in the model. World = base frame B. Leg i's cylinder frame C_i
has its origin at B_i and, at zero universal-joint angles, its z axis along
the leg at the home pose; the universal joint turns about C_i's x, then y.
The rod frame R_i has the same orientation as C_i and its origin at the rod
tip, so the prismatic coordinate is the limb length l_i (joint centre to
joint centre) and its limits are the stroke limits.

Run ``python -m spft_drake.multibody.sdf_model`` after editing either data
file; ``tests/test_multibody_model.py`` fails while the committed files differ
from what this produces.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix

from spft_drake import MODELS_DIR
from spft_drake.core.geometry import REFERENCE_PLATFORM, PlatformGeometry, load_platform
from spft_drake.multibody.model_data import MULTIBODY_DATA, MultibodyData, PayloadData, load_multibody_data

#: ROS package name of ``models/`` (``package://spft_drake_models/...``).
PACKAGE_NAME = "spft_drake_models"
PLATFORM_SDF = "stewart_platform.sdf"
FIXTURES_SDF = "fixtures.sdf"
MODEL_NAME = "stewart_platform"
PLATFORM_BODY = "platform"
BASE_BODY = "base"


def platform_url() -> str:
    """``package://`` URI of the platform model."""
    return f"package://{PACKAGE_NAME}/{PLATFORM_SDF}"


def payload_file(name: str) -> str:
    return f"payload_{name}.sdf"


def cylinder_body(i: int) -> str:
    """Name of leg i's lower cylinder (i = 0..5)."""
    return f"cylinder_{i + 1}"


def rod_body(i: int) -> str:
    """Name of leg i's piston rod (i = 0..5)."""
    return f"rod_{i + 1}"


def universal_joint(i: int) -> str:
    return f"u_joint_{i + 1}"


def prismatic_joint(i: int) -> str:
    return f"leg_{i + 1}"


def leg_rotations(geometry: PlatformGeometry) -> np.ndarray:
    """R_BC_i (6, 3, 3): z along leg i at the home pose, x horizontal."""
    L = geometry.A + geometry.home_pose[:3] - geometry.B
    R = np.empty((6, 3, 3))
    for i, leg in enumerate(L):
        z = leg / np.linalg.norm(leg)
        x = np.cross([0.0, 0.0, 1.0], z)
        x /= np.linalg.norm(x)
        R[i] = np.column_stack([x, np.cross(z, x), z])
    return R


def _num(v: float) -> str:
    s = f"{float(v):.12g}"
    return "0" if s == "-0" else s


def _vec(v) -> str:
    return " ".join(_num(x) for x in v)


def _pose(p, R=None) -> str:
    rpy = np.zeros(3) if R is None else RollPitchYaw(RotationMatrix(np.asarray(R))).vector()
    return f"<pose>{_vec(p)} {_vec(rpy)}</pose>"


def placed(text: str, p_WB, R_WB=None) -> str:
    """A platform model's SDFormat (``platform_sdf``) with its model frame, the base frame B, at (p_WB, R_WB) in W.

    SDFormat places a top-level model by its ``<pose>``: the base weld, the
    legs' links and the platform's default pose all follow it.
    """
    tag = f'<model name="{MODEL_NAME}">\n'
    if tag not in text:
        raise ValueError(f"not a platform model: no {tag.strip()}")
    return text.replace(tag, f"{tag}    {_pose(p_WB, R_WB)}\n", 1)


def _inertial(mass: float, com, diag, indent: str) -> str:
    ixx, iyy, izz = diag
    return (
        f"{indent}<inertial>\n"
        f"{indent}  {_pose(com)}\n"
        f"{indent}  <mass>{_num(mass)}</mass>\n"
        f"{indent}  <inertia><ixx>{_num(ixx)}</ixx><iyy>{_num(iyy)}</iyy><izz>{_num(izz)}</izz>"
        f"<ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia>\n"
        f"{indent}</inertial>\n"
    )


def cylinder_inertia(mass: float, radius: float, length: float):
    """Principal moments (kg m^2) of a solid cylinder about its barycentre, its axis along z."""
    side = mass * (3 * radius**2 + length**2) / 12.0
    return side, side, mass * radius**2 / 2.0


def box_inertia(mass: float, size):
    """Principal moments (kg m^2) of a solid box about its barycentre."""
    a, b, c = size
    return mass * (b**2 + c**2) / 12.0, mass * (a**2 + c**2) / 12.0, mass * (a**2 + b**2) / 12.0


def _visual(name: str, pose: str, shape: str, rgba, indent: str) -> str:
    return (
        f'{indent}<visual name="{name}">\n'
        f"{indent}  {pose}\n"
        f"{indent}  <geometry>{shape}</geometry>\n"
        f"{indent}  <material><diffuse>{_vec(rgba)}</diffuse></material>\n"
        f"{indent}</visual>\n"
    )


def _cyl(radius: float, length: float) -> str:
    return f"<cylinder><radius>{_num(radius)}</radius><length>{_num(length)}</length></cylinder>"


def _box(size) -> str:
    return f"<box><size>{_vec(size)}</size></box>"


_HEADER = """<?xml version="1.0"?>
<!-- GENERATED by `python -m spft_drake.multibody.sdf_model` from
     models/reference_platform.yaml and models/multibody.yaml: do not edit. -->
<sdf version="1.9" xmlns:drake="http://drake.mit.edu">
"""


def _link(name: str, pose: str | None, inertial: str, visual: str) -> str:
    """A ``<link>`` element: its pose (None: at its model's frame), inertial and visual."""
    pose_line = "" if pose is None else f"      {pose}\n"
    return f'    <link name="{name}">\n{pose_line}{inertial}{visual}    </link>\n'


def _cylinder_link(name: str, pose: str, mass: float, com, radius: float, length: float, visual: str, z: float, rgba):
    """A link that is a solid cylinder along its z (``com`` its barycentre), drawn as one centred at z."""
    return _link(
        name,
        pose,
        _inertial(mass, com, cylinder_inertia(mass, radius, length), "      "),
        _visual(visual, _pose([0, 0, z]), _cyl(radius, length), rgba, "      "),
    )


def platform_sdf(geometry: PlatformGeometry, data: MultibodyData) -> str:
    """The SDFormat text of the platform model (base, platform, legs, closures)."""
    R_BC = leg_rotations(geometry)
    s = [_HEADER, f'  <model name="{MODEL_NAME}">\n']
    # The base is welded; its inertia never enters the dynamics.
    base_disc = _cyl(data.base.radius, data.base.thickness)
    s.append(
        _link(
            BASE_BODY,
            None,
            _inertial(1.0, [0, 0, 0], [1.0, 1.0, 1.0], "      "),
            _visual("base_disc", _pose([0, 0, -data.base.thickness / 2]), base_disc, [0.35, 0.35, 0.4, 1], "      "),
        )
    )
    s.append(f'    <joint name="base_weld" type="fixed"><parent>world</parent><child>{BASE_BODY}</child></joint>\n')
    p = data.platform
    s.append(
        _cylinder_link(
            PLATFORM_BODY,
            _pose(geometry.home_pose[:3]),
            geometry.platform.mass,
            geometry.platform.barycenter,
            p.radius,
            p.thickness,
            "platform_disc",
            p.thickness / 2,
            [0.8, 0.55, 0.2, 1],
        )
    )
    for i in range(6):
        s += [_leg_links(geometry, data, i, R_BC[i]), _leg_joints(geometry, data, i)]
    for i in range(6):
        s.append(
            "    <drake:ball_constraint>\n"
            f"      <drake:ball_constraint_body_A>{rod_body(i)}</drake:ball_constraint_body_A>\n"
            f"      <drake:ball_constraint_body_B>{PLATFORM_BODY}</drake:ball_constraint_body_B>\n"
            "      <drake:ball_constraint_p_AP>0 0 0</drake:ball_constraint_p_AP>\n"
            f"      <drake:ball_constraint_p_BQ>{_vec(geometry.A[i])}</drake:ball_constraint_p_BQ>\n"
            "    </drake:ball_constraint>\n"
        )
    s.append("  </model>\n</sdf>\n")
    return "".join(s)


def _leg_links(geometry: PlatformGeometry, data: MultibodyData, i: int, R_BC) -> str:
    """Leg i's lower cylinder and piston rod, both framed at B_i with z along the leg at home (R_BC)."""
    leg, lm = data.leg, geometry.legs
    pose = _pose(geometry.B[i], R_BC)
    cylinder = _cylinder_link(
        cylinder_body(i),
        pose,
        lm.cylinder_mass,
        [0, 0, lm.cylinder_barycenter_from_base],
        leg.cylinder_radius,
        leg.cylinder_length,
        "cylinder",
        leg.cylinder_length / 2,
        [0.2, 0.3, 0.6, 1],
    )
    # At zero prismatic position the rod tip sits on B_i: the coordinate is the limb length.
    rod = _cylinder_link(
        rod_body(i),
        pose,
        lm.rod_mass,
        [0, 0, -lm.rod_barycenter_from_platform],
        leg.rod_radius,
        leg.rod_length,
        "rod",
        -leg.rod_length / 2,
        [0.75, 0.75, 0.78, 1],
    )
    return cylinder + rod


def _leg_joints(geometry: PlatformGeometry, data: MultibodyData, i: int) -> str:
    """Leg i's universal joint (base to cylinder) and PD-actuated prismatic joint (cylinder to rod)."""
    leg, c, r = data.leg, cylinder_body(i), rod_body(i)
    return (
        f'    <joint name="{universal_joint(i)}" type="universal">\n'
        f"      <parent>{BASE_BODY}</parent><child>{c}</child>\n"
        f"      <axis><xyz>1 0 0</xyz><limit><effort>0</effort></limit></axis>\n"
        f"      <axis2><xyz>0 1 0</xyz><limit><effort>0</effort></limit></axis2>\n"
        f"    </joint>\n"
        f'    <joint name="{prismatic_joint(i)}" type="prismatic">\n'
        f"      <parent>{c}</parent><child>{r}</child>\n"
        f"      <axis><xyz>0 0 1</xyz>\n"
        f"        <limit><lower>{_num(geometry.stroke.min_length)}</lower>"
        f"<upper>{_num(geometry.stroke.max_length)}</upper><effort>{_num(leg.effort_limit)}</effort></limit>\n"
        f"      </axis>\n"
        f'      <drake:controller_gains p="{_num(leg.kp)}" d="{_num(leg.kd)}"/>\n'
        f"    </joint>\n"
    )


def rigid_attachment_sdf(model_name: str, mass: float, barycenter, size, rgba) -> str:
    """A one-link model whose frame is P (the station welds it to the platform)."""
    inertial = _inertial(mass, barycenter, box_inertia(mass, size), "      ")
    link = _link(model_name, None, inertial, _visual(model_name, _pose(barycenter), _box(size), rgba, "      "))
    return f'{_HEADER}  <model name="{model_name}">\n{link}  </model>\n</sdf>\n'


def fixtures_sdf(geometry: PlatformGeometry, data: MultibodyData) -> str:
    f = geometry.fixtures
    return rigid_attachment_sdf("fixtures", f.mass, f.barycenter, data.fixtures.size, [0.3, 0.6, 0.3, 0.6])


def payload_sdf(name: str, payload: PayloadData) -> str:
    return rigid_attachment_sdf(f"payload_{name}", payload.mass, payload.barycenter, payload.size, [0.7, 0.2, 0.2, 0.8])


PACKAGE_XML = f"""<?xml version="1.0"?>
<!-- GENERATED by `python -m spft_drake.multibody.sdf_model`: do not edit. -->
<package format="2">
  <name>{PACKAGE_NAME}</name>
  <version>0.1.0</version>
  <description>SDFormat models of the spft_drake Stewart platform.</description>
  <maintainer email="spft@example.invalid">spft_drake</maintainer>
  <license>MIT</license>
</package>
"""


def generated_files(geometry: PlatformGeometry, data: MultibodyData) -> dict[str, str]:
    """File name (in models/) -> text, for everything this module generates."""
    files = {
        "package.xml": PACKAGE_XML,
        PLATFORM_SDF: platform_sdf(geometry, data),
        FIXTURES_SDF: fixtures_sdf(geometry, data),
    }
    for name, payload in sorted(data.payloads.items()):
        files[payload_file(name)] = payload_sdf(name, payload)
    return files


def write_models(out_dir: Path = MODELS_DIR, *, platform: Path = REFERENCE_PLATFORM, data: Path = MULTIBODY_DATA):
    """Write the generated files; returns their paths."""
    files = generated_files(load_platform(platform), load_multibody_data(data))
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in files.items():
        path = out_dir / name
        path.write_text(text)
        paths.append(path)
    return paths


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=MODELS_DIR, help="output folder (default: models/)")
    args = parser.parse_args(argv)
    for path in write_models(args.out):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

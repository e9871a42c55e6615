"""URDF of the BHG-6, generated from `GripperParams` (the generator is the source of truth).

`standalone_urdf()` is the gripper alone (root link `palm`), committed as
`assets/bhg6.urdf` for other tools; `python -m app.gripper.urdf` rewrites it and a
test keeps it in sync. `arm_with_gripper_urdf()` joins the gripper onto an arm's
flange with a fixed joint, so arm and gripper are one multibody: an exact mount,
and one body for self-collision and planning.
"""
from __future__ import annotations

import hashlib
import os
import re
import tempfile
from pathlib import Path

import pybullet_data

from app.gripper.params import FINGERS, GripperParams

ASSETS = Path(__file__).resolve().parents[2] / "assets"
STANDALONE_PATH = ASSETS / "bhg6.urdf"
GENERATED_DIR = ASSETS / "generated"

LINK_RGBA = "0.88 0.88 0.85 1"
PAD_RGBA = "0.25 0.25 0.27 1"


def side_sign(finger: str) -> int:
    """+1 for finger a (at -x, closes towards +x), -1 for finger b."""
    return 1 if finger == "a" else -1


def box_inertia(mass: float, size, extra: float = 0.0) -> tuple[float, float, float]:
    """Principal inertia of a solid box about its centre, plus isotropic `extra`."""
    x, y, z = size
    return (mass / 12 * (y * y + z * z) + extra, mass / 12 * (x * x + z * z) + extra,
            mass / 12 * (x * x + y * y) + extra)


def finger_link_inertias(params: GripperParams) -> dict[str, tuple[float, float, float]]:
    """Inertia diagonal of each moving finger link (suffix after 'a_' / 'b_'), with the
    armature. PyBullet recomputes URDF inertias from collision shapes unless told
    otherwise, so the gripper also sets these after loading."""
    g, m, arm = params.geometry, params.mass, params.joints.armature_kgm2
    return {
        "knuckle": box_inertia(m.knuckle_kg, (0.012, 0.012, g.axis_offset_m), arm),
        "proximal": box_inertia(m.proximal_kg, (g.link_depth_m, g.link_width_m, g.proximal_length_m), arm),
        "distal": box_inertia(m.distal_kg, (g.link_depth_m, g.link_width_m, g.distal_length_m), arm),
    }


def _inertia_xml(inertia) -> str:
    ixx, iyy, izz = inertia
    return f'<inertia ixx="{ixx:.6g}" iyy="{iyy:.6g}" izz="{izz:.6g}" ixy="0" ixz="0" iyz="0"/>'


def _box_link(name: str, mass: float, size, centre, rgba: str, extra_inertia: float = 0.0) -> str:
    s = " ".join(f"{v:.6g}" for v in size)
    c = " ".join(f"{v:.6g}" for v in centre)
    return f"""  <link name="{name}">
    <inertial><origin xyz="{c}" rpy="0 0 0"/><mass value="{mass:.6g}"/>{_inertia_xml(box_inertia(mass, size, extra_inertia))}</inertial>
    <visual><origin xyz="{c}" rpy="0 0 0"/><geometry><box size="{s}"/></geometry><material name="{name}_m"><color rgba="{rgba}"/></material></visual>
    <collision><origin xyz="{c}" rpy="0 0 0"/><geometry><box size="{s}"/></geometry></collision>
  </link>
"""


def _joint(name: str, kind: str, parent: str, child: str, xyz, axis=None, limits=None) -> str:
    o = " ".join(f"{v:.6g}" for v in xyz)
    text = f'  <joint name="{name}" type="{kind}">\n    <parent link="{parent}"/><child link="{child}"/>\n'
    text += f'    <origin xyz="{o}" rpy="0 0 0"/>\n'
    if axis is not None:
        text += f'    <axis xyz="{" ".join(f"{v:g}" for v in axis)}"/>\n'
    if limits is not None:
        text += f'    <limit lower="{limits[0]:.6g}" upper="{limits[1]:.6g}" effort="20" velocity="20"/>\n'
        text += '    <dynamics damping="0" friction="0"/>\n'
    return text + "  </joint>\n"


def _span(span: tuple[float, float]) -> float:
    return span[1] - span[0]


def gripper_xml(params: GripperParams, prefix: str = "") -> str:
    """Links and joints of one gripper; its root link is `{prefix}palm`."""
    g, m, j = params.geometry, params.mass, params.joints
    px, py, pz = g.palm_size_m
    arm = j.armature_kgm2
    parts = [_box_link(f"{prefix}palm", m.palm_kg, (px, py, pz), (0, 0, pz / 2), LINK_RGBA)]
    for f in FINGERS:
        s = side_sign(f)
        n = f"{prefix}{f}_"
        parts += [
            _joint(f"{n}root_lateral", "revolute", f"{prefix}palm", f"{n}knuckle", (-s * g.finger_root_x_m, 0, pz),
                   (-1, 0, 0), (j.lower_rad["root_lateral"], j.upper_rad["root_lateral"])),
            _box_link(f"{n}knuckle", m.knuckle_kg, (0.012, 0.012, g.axis_offset_m), (0, 0, g.axis_offset_m / 2),
                      LINK_RGBA, arm),
        ]
        parts += _phalanx(params, f, n, "proximal", f"{n}knuckle", "root_flexion", g.axis_offset_m,
                          g.proximal_length_m, m.proximal_kg, g.proximal_pad_span)
        parts += _phalanx(params, f, n, "distal", f"{n}proximal", "tip", g.proximal_length_m,
                          g.distal_length_m, m.distal_kg, g.distal_pad_span)
    return "".join(parts)


def _phalanx(params: GripperParams, finger: str, n: str, name: str, parent: str, joint: str, joint_z: float,
             length: float, mass: float, pad_span: tuple[float, float]) -> list[str]:
    """A finger segment: its revolute joint, the link, and the silicone pad on its inner face."""
    g, j = params.geometry, params.joints
    s = side_sign(finger)
    depth, width, pad = g.link_depth_m, g.link_width_m, g.pad_thickness_m
    return [
        _joint(f"{n}{joint}", "revolute", parent, f"{n}{name}", (0, 0, joint_z), (0, s, 0),
               (j.lower_rad[joint], j.upper_rad[joint])),
        _box_link(f"{n}{name}", mass, (depth, width, length), (0, 0, length / 2), LINK_RGBA, j.armature_kgm2),
        _joint(f"{n}{name}_pad_mount", "fixed", f"{n}{name}", f"{n}{name}_pad",
               (s * (depth + pad) / 2, 0, sum(pad_span) / 2 * length)),
        _box_link(f"{n}{name}_pad", params.mass.pad_kg, (pad, width, _span(pad_span) * length), (0, 0, 0), PAD_RGBA),
    ]


def standalone_urdf(params: GripperParams = GripperParams()) -> str:
    return f'<?xml version="1.0"?>\n<!-- generated by app/gripper/urdf.py; do not edit -->\n' \
           f'<robot name="bhg6">\n{gripper_xml(params)}</robot>\n'


def arm_with_gripper_urdf(arm_urdf: str, flange_link: str, params: GripperParams = GripperParams()) -> str:
    """Path of a URDF with the gripper fixed on the arm's flange (cached by content)."""
    source = Path(pybullet_data.getDataPath()) / arm_urdf
    text = source.read_text()
    # Mesh paths: package:// and relative ones resolve against the arm's own folder.
    text = text.replace("package://", f"{source.parent}/")
    text = re.sub(r'filename="(?!/)([^"]+\.(?:stl|obj|dae|STL|OBJ))"', rf'filename="{source.parent}/\1"', text)
    mount = _joint("flange_to_palm", "fixed", flange_link, "palm", (0, 0, 0))
    combined = text.replace("</robot>", f"{mount}{gripper_xml(params)}</robot>")
    digest = hashlib.sha1(combined.encode()).hexdigest()[:12]
    path = GENERATED_DIR / f"{Path(arm_urdf).stem}_bhg6_{digest}.urdf"
    if not path.exists():
        GENERATED_DIR.mkdir(parents=True, exist_ok=True)
        # Write-then-rename: parallel workers may generate the same file at once.
        fd, tmp = tempfile.mkstemp(dir=GENERATED_DIR, suffix=".tmp")
        with os.fdopen(fd, "w") as f:
            f.write(combined)
        os.replace(tmp, path)
    return str(path)


if __name__ == "__main__":
    STANDALONE_PATH.write_text(standalone_urdf())
    print(f"wrote {STANDALONE_PATH}")

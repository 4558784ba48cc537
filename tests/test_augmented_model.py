"""Eq. 20 against an augmented Pinocchio model: X and Y prismatic joints (z'' = 0) at the supporting hip, knee
and ankle. The generalized forces of rnea on those coordinates are the joint reactions (design section 1)."""

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from conftest import muscle_loaded_frames, planar_fext

LEG = {"right": ("right_hip", "right_knee", "right_ankle"), "left": ("left_hip", "left_knee", "left_ankle")}


def augmented_model(model, side):
    """The model's URDF with each leg hinge preceded by prismatic joints along the parent's x and y axes."""
    tree = ET.parse(model.urdf_path)
    robot = tree.getroot()
    for name in LEG[side]:
        joint = robot.find(f"joint[@name='{name}']")
        parent = joint.find("parent").get("link")
        origin = joint.find("origin")
        for k, axis in enumerate(("1 0 0", "0 1 0")):
            ET.SubElement(robot, "link", name=f"{name}_z{k}")  # massless: z'' is held at zero
            pj = ET.SubElement(robot, "joint", name=f"{name}_open_{'xy'[k]}", type="prismatic")
            ET.SubElement(pj, "parent", link=parent if k == 0 else f"{name}_z0")
            ET.SubElement(pj, "child", link=f"{name}_z{k}")
            ET.SubElement(pj, "origin", xyz=origin.get("xyz") if k == 0 else "0 0 0", rpy="0 0 0")
            ET.SubElement(pj, "axis", xyz=axis)
            ET.SubElement(pj, "limit", lower="-1", upper="1", effort="1e6", velocity="10")
        joint.find("parent").set("link", f"{name}_z1")
        origin.set("xyz", "0 0 0")
    root = pin.JointModelComposite(pin.JointModelPX())
    root.addJoint(pin.JointModelPY())
    root.addJoint(pin.JointModelRZ())
    pm = pin.buildModelFromXML(ET.tostring(robot, encoding="unicode"), root, "root")
    pm.gravity = pin.Motion(np.array([0.0, -9.81, 0.0]), np.zeros(3))
    return pm


def _to_augmented(model, pm, x):
    out = np.zeros(pm.nv)
    out[:3] = x[:3]
    for j, name in enumerate(model.joint_names):
        out[pm.idx_vs[pm.getJointId(name)]] = x[model.hinge_v_index[j]]
    return out


@pytest.mark.parametrize("side", ["right", "left"])
def test_prismatic_generalized_forces_are_eq20_reactions(model, side):
    f = muscle_loaded_frames(model, side, state_seed=6, force_seed=7)
    q, v, a, theta, ours = f.q, f.v, f.a, f.theta, f.ours
    pm = augmented_model(model, side)
    data = pm.createData()
    for k in range(3):
        qa, va, aa = (_to_augmented(model, pm, x[k]) for x in (q, v, a))
        pin.forwardKinematics(pm, data, qa)
        fext = planar_fext(model, pm, data, f.loads(k))
        tau = pin.rnea(pm, data, qa, va, aa, fext)
        for jj, name in enumerate(LEG[side]):
            parent = model.parent[model.joint_names.index(name) + 1]
            c, s = np.cos(theta[k, parent]), np.sin(theta[k, parent])
            local = np.array([tau[pm.idx_vs[pm.getJointId(f"{name}_open_{ax}")]] for ax in "xy"])
            world = np.array([c * local[0] - s * local[1], s * local[0] + c * local[1]])
            assert np.abs(world - ours[k, 2 * jj : 2 * jj + 2]).max() < 1e-8 * (1 + np.abs(world).max())

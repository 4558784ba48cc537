"""Load a conforming planar URDF (jumper/models/README.md) into a :class:`JumperModel`, validating it first.

The URDF is read by :mod:`jumper.model.urdf_reader` (the standard library's expat; ``yourdfpy``, which it
matches on valid files, took ~0.5 s to import) and checked (names, hinge axes, planar origins, masses) so that a
non-conforming file fails with a message naming the link or joint, then built with Pinocchio under a composite
PX·PY·RZ root joint at the head point T (nq = nv = 16, world-axis base coordinates) with gravity (0, -9.81, 0).

The bundled model files are package data (``jumper/models``), found through :mod:`importlib.resources` so that
they are there in any install (wheel, editable or source tree).
"""

from __future__ import annotations

import atexit
import contextlib
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin

from jumper.errors import JumperError
from jumper.model.muscle_set import find_muscle_file, read_muscle_set
from jumper.model.names import (
    CONTACT_FRAMES,
    JOINT_NAMES,
    LANDMARK_FRAMES,
    N_SEGMENTS,
    PARENT_SEGMENT,
    SEGMENT_NAMES,
)
from jumper.model.urdf_reader import read_urdf

GRAVITY = 9.81
"""Gravity acceleration [m/s^2] (jumper/models/README.md, Signs)."""



def _real_dir(resource) -> Path:
    """Return a package-data folder (an :mod:`importlib.resources` Traversable) as a folder on disk.

    Installed packages (wheel, editable, source tree) are folders and the path is returned as is. A zipped package
    is extracted once, into a temporary folder removed at exit (``as_file`` on a folder needs Python >= 3.12).
    """
    if isinstance(resource, Path):
        return resource
    stack = contextlib.ExitStack()
    atexit.register(stack.close)
    return Path(stack.enter_context(resources.as_file(resource)))


MODELS_DIR: Path = _real_dir(resources.files("jumper") / "models")
"""Folder of the bundled model files: URDF, anthropometry and muscle TOML, ``mappings/``."""
DEFAULT_URDF = MODELS_DIR / "blajer2013_subject.urdf"
"""The paper's subject (76 kg, 1.79 m)."""
_PLANAR_TOL = 1e-9


@dataclass
class JumperModel:
    """A loaded jumper: the Pinocchio model plus the planar tree in paper order, in SI units.

    Attributes
    ----------
    urdf_path : pathlib.Path
        The file it was loaded from.
    mass : float
        Total mass [kg].
    segment_names, joint_names : tuple of str
        URDF link and hinge names in paper order (the public contract, docs/architecture.md).
    contact_frames : dict
        ``{"right": link, "left": link}`` of the contact points P.
    pin_model : pinocchio.Model
        Built with the PX·PY·RZ root; joint order is Pinocchio's, mapped by name in ``hinge_v_index``.
    parent : ndarray, shape (14,)
        0-based parent segment (-1 for the head).
    joint_xy : ndarray, shape (14, 2)
        Proximal hinge of each segment in its parent's frame [m] (zeros for the head: T is its origin).
    com_xy : ndarray, shape (14, 2)
        Centre of mass in the segment frame [m].
    masses, inertias : ndarray, shape (14,)
        m_i [kg] and J_Ci [kg m^2].
    contact_xy, heel_xy, toe_xy : dict of ndarray, shape (2,)
        Points of each foot in the foot frame [m] (heel and toe may be NaN if the URDF has no landmarks).
    hand_xy : dict of ndarray, shape (2,)
        Hand tip in the forearm frame [m] (link ``<side>_hand_tip``; NaN if absent).
    hinge_sign : ndarray, shape (13,)
        +1 if the URDF hinge axis is +Z, -1 if -Z (Pinocchio's coordinate is then minus the +Z angle).
    hinge_v_index : ndarray, shape (13,)
        Index of each hinge (paper order) in Pinocchio's q and v.
    muscles : object or None
        Muscle set loaded from the sibling ``*_muscles.toml`` file, if any.
    """

    urdf_path: Path
    mass: float
    segment_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    contact_frames: dict[str, str]
    pin_model: object
    parent: np.ndarray
    joint_xy: np.ndarray
    com_xy: np.ndarray
    masses: np.ndarray
    inertias: np.ndarray
    contact_xy: dict[str, np.ndarray]
    heel_xy: dict[str, np.ndarray]
    toe_xy: dict[str, np.ndarray]
    hand_xy: dict[str, np.ndarray]
    hinge_sign: np.ndarray
    hinge_v_index: np.ndarray
    muscles: object | None = None
    subtree: np.ndarray = field(init=False, repr=False)
    path_to: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        # subtree[k, i] = 1 if segment i is segment k or lies beyond it; path_to[i, k] = 1 if k is on the way
        # from the head to i (k's proximal joint is crossed), i.e. path_to = subtree.T. Parents come before their
        # children (the tree sums of dynamics.determinate.subtree_sums rely on it)
        if any(not -1 <= int(self.parent[k]) < k for k in range(N_SEGMENTS)):
            raise JumperError(f"segment parents {list(self.parent)}: each parent must come before its child")
        sub = np.zeros((N_SEGMENTS, N_SEGMENTS))
        for i in range(N_SEGMENTS):
            k = i
            while k >= 0:
                sub[k, i] = 1.0
                k = self.parent[k]
        self.subtree = sub
        self.path_to = sub.T.copy()

    @property
    def weight(self) -> float:
        """Body weight G = m g [N]."""
        return self.mass * GRAVITY

    def __repr__(self):
        return f"JumperModel({self.urdf_path.name!r}, mass={self.mass:.3f} kg)"


def _fail(path: Path, what: str):
    raise JumperError(f"{path}: {what}")


def _placement(T: np.ndarray | None) -> np.ndarray:
    """Return an element's origin (4, 4); without ``<origin>`` it sits at its parent's frame (identity)."""
    return np.eye(4) if T is None else T


def _check_planar(path: Path, what: str, T: np.ndarray | None):
    T = _placement(T)
    R = T[:3, :3]
    if np.max(np.abs(R - np.eye(3))) > _PLANAR_TOL:
        _fail(path, f"{what} has a rotated origin (rpy must be 0 0 0 in a conforming URDF)")
    if abs(T[2, 3]) > _PLANAR_TOL:
        _fail(path, f"{what} has a non-planar origin (z = {T[2, 3]!r}, must be 0)")


def _validate(path: Path, urdf) -> dict:
    links, joints = urdf.link_map, urdf.joint_map
    for name in SEGMENT_NAMES:
        if name not in links:
            _fail(path, f"missing segment link '{name}'")
        inertial = links[name].inertial
        if inertial is None or inertial.mass is None:
            _fail(path, f"segment '{name}' has no <inertial> mass")
        if not inertial.mass > 0:
            _fail(path, f"segment '{name}' has a non-positive mass ({inertial.mass!r} kg)")
        izz = float(inertial.inertia[2, 2]) if inertial.inertia is not None else 0.0
        if not izz > 0:
            _fail(path, f"segment '{name}' has a non-positive inertia izz ({izz!r} kg m^2)")
        origin = inertial.origin if inertial.origin is not None else np.eye(4)
        _check_planar(path, f"inertial of segment '{name}'", origin)
    sign = np.ones(len(JOINT_NAMES))
    for j, name in enumerate(JOINT_NAMES):
        if name not in joints:
            _fail(path, f"missing hinge '{name}'")
        joint = joints[name]
        if joint.type not in ("revolute",):
            _fail(path, f"hinge '{name}' is of type '{joint.type}', must be 'revolute' (not continuous)")
        parent, child = SEGMENT_NAMES[PARENT_SEGMENT[j + 1]], SEGMENT_NAMES[j + 1]
        if joint.parent != parent or joint.child != child:
            _fail(path, f"hinge '{name}' must join '{parent}' -> '{child}', joins '{joint.parent}' -> '{joint.child}'")
        axis = np.asarray(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0), dtype=float)
        length = float(np.linalg.norm(axis))
        if not length > 0:  # 0 0 0 (or NaN): no direction to turn about
            _fail(path, f"hinge '{name}' has a zero axis (axis xyz={axis.tolist()}, must be 0 0 1 or 0 0 -1)")
        axis = axis / length
        if abs(abs(axis[2]) - 1.0) > 1e-9:
            _fail(path, f"hinge '{name}' is not about +-Z (axis {axis.tolist()})")
        sign[j] = np.sign(axis[2])
        _check_planar(path, f"hinge '{name}'", joint.origin if joint.origin is not None else np.eye(4))
    for name, link in links.items():  # Pinocchio would merge such a mass into a segment the model does not know of
        if name not in SEGMENT_NAMES and link.inertial is not None and (link.inertial.mass or 0.0) != 0.0:
            _fail(path, f"link '{name}' carries mass ({link.inertial.mass!r} kg) but is not one of the 14 segments: "
                        f"put its mass into its segment's <inertial>")
    for side, frame in CONTACT_FRAMES.items():
        owner = [j for j in joints.values() if j.child == frame]
        if not owner or owner[0].type != "fixed" or owner[0].parent != f"{side}_foot":
            _fail(path, f"missing contact point '{frame}' (a link on a fixed joint of '{side}_foot')")
        _check_planar(path, f"contact joint of '{frame}'", owner[0].origin)
        x = float(_placement(owner[0].origin)[0, 3])
        if not x > 0:  # the foot frame's x runs from the ankle to P: x is the foot length l_P
            _fail(path, f"contact point '{frame}' is at x = {x!r} m in '{side}_foot': it must lie ahead of the ankle "
                        f"(x > 0, the foot length l_P; the foot frame's x runs from the ankle to P)")
    return {"sign": sign}


def load_model(path: str | Path | None = None) -> JumperModel:
    """Load a conforming URDF; with no argument, the paper's subject (76 kg, 1.79 m).

    Parameters
    ----------
    path : str or pathlib.Path, optional
        URDF file following ``jumper/models/README.md``. A sibling file ``<stem>_muscles.toml`` (or the default muscle
        file for the bundled model) enables the muscle analysis.

    Returns
    -------
    JumperModel
    """
    if path is not None and not isinstance(path, str | os.PathLike):
        raise JumperError(f"load_model: a URDF path is needed, got {type(path).__name__} ({path!r})")
    path = DEFAULT_URDF if path is None else Path(path)
    path = path.resolve()
    urdf = read_urdf(path)
    checks = _validate(path, urdf)

    root = pin.JointModelComposite(pin.JointModelPX())
    root.addJoint(pin.JointModelPY())
    root.addJoint(pin.JointModelRZ())
    try:
        pm = pin.buildModelFromUrdf(str(path), root, "root")
    except Exception as exc:
        raise JumperError(f"{path}: Pinocchio cannot build the model ({exc})") from None
    pm.gravity = pin.Motion(np.array([0.0, -GRAVITY, 0.0]), np.zeros(3))
    pin_mass = float(sum(inertia.mass for inertia in pm.inertias))

    links, joints = urdf.link_map, urdf.joint_map
    parent = np.array(PARENT_SEGMENT)
    joint_xy = np.zeros((N_SEGMENTS, 2))
    com_xy = np.zeros((N_SEGMENTS, 2))
    masses = np.zeros(N_SEGMENTS)
    inertias = np.zeros(N_SEGMENTS)
    for i, name in enumerate(SEGMENT_NAMES):
        inertial = links[name].inertial
        assert inertial is not None and inertial.mass is not None and inertial.inertia is not None  # _validate
        com_xy[i] = _placement(inertial.origin)[:2, 3]
        masses[i] = inertial.mass
        inertias[i] = inertial.inertia[2, 2]
        if i > 0:
            joint_xy[i] = _placement(joints[JOINT_NAMES[i - 1]].origin)[:2, 3]

    def point(frame: str) -> np.ndarray:
        owner = [j for j in joints.values() if j.child == frame]
        return _placement(owner[0].origin)[:2, 3].copy() if owner else np.full(2, np.nan)

    contact = {s: point(f) for s, f in CONTACT_FRAMES.items()}
    heel = {s: point(LANDMARK_FRAMES[s][0]) for s in CONTACT_FRAMES}
    toe = {s: point(LANDMARK_FRAMES[s][1]) for s in CONTACT_FRAMES}
    hand = {s: point(f"{s}_hand_tip") for s in CONTACT_FRAMES}
    hinge_v = np.array([pm.idx_vs[pm.getJointId(n)] for n in JOINT_NAMES])
    if abs(pin_mass - masses.sum()) > 1e-9 * masses.sum():  # the two parsers must read the same body
        _fail(path, f"Pinocchio reads {pin_mass:.6g} kg but the segments' <inertial> masses sum to "
                    f"{masses.sum():.6g} kg")
    # add a frame at every segment's centre of mass (name "<segment>_com"), for Jacobians and external forces
    for i, name in enumerate(SEGMENT_NAMES):
        body = pm.getFrameId(name)
        f = pm.frames[body]
        placement = f.placement * pin.SE3(np.eye(3), np.array([com_xy[i, 0], com_xy[i, 1], 0.0]))
        pm.addFrame(pin.Frame(f"{name}_com", f.parentJoint, body, placement, pin.FrameType.OP_FRAME))

    model = JumperModel(
        urdf_path=path,
        mass=float(masses.sum()),
        segment_names=SEGMENT_NAMES,
        joint_names=JOINT_NAMES,
        contact_frames=dict(CONTACT_FRAMES),
        pin_model=pm,
        parent=parent,
        joint_xy=joint_xy,
        com_xy=com_xy,
        masses=masses,
        inertias=inertias,
        contact_xy=contact,
        heel_xy=heel,
        toe_xy=toe,
        hand_xy=hand,
        hinge_sign=checks["sign"],
        hinge_v_index=hinge_v,
    )
    muscle_file = find_muscle_file(path)
    if muscle_file is not None:
        model.muscles = read_muscle_set(muscle_file)
    return model

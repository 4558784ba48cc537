"""The playback file (``playback.npz``) the viewer plays: this module owns its format, writing and reading.

Format version 2 (``format_version``). Arrays per frame N: ``time`` (N,) [s], strictly increasing;
``joint_positions`` (N, 14, 2) [m]; ``theta`` (N, 14) [rad]; ``ground_reaction`` (N, 3) [N, N, N m] computed, at
``contact_point`` (N, 2) [m]; ``joint_reactions`` (N, 6) [N] at ``reaction_points`` (N, 3, 2) [m] (supporting
hip, knee, ankle); ``support`` (N,) Support codes; ``centre_of_mass`` (N, 2) [m]; and ``body_weight`` G [N],
``segment_lengths`` (14,) [m], ``synthetic``, ``format_version``.

Optional (absent when the run has none): ``points`` (N, P, 2) [m] the recorded base points with ``point_names``
(P,); ``measured_forces`` (N, 2, 3) each foot's measured (R_x, R_y [N], M_P [N m]) from the plates, right then
left (:data:`~jumper.model.vocabulary.SIDES`), acting at ``measured_points`` (N, 2, 2) [m], that foot's point P.

Version 1 files (no ``format_version``, no ``centre_of_mass`` nor optional arrays) are still read.
"""

from __future__ import annotations

import zipfile
import zlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from jumper.errors import JumperError
from jumper.model.kinematics import point_position
from jumper.model.names import LEG_JOINTS, LEG_SEGMENTS, N_SEGMENTS
from jumper.model.vocabulary import SIDES, Support
from jumper.recordings.base_points import distal_points
from jumper.recordings.writers import atomic_open

FILE_NAME = "playback.npz"
FORMAT_VERSION = 2
"""Version written by :func:`write_playback`; :func:`read_playback` reads this one and older ones."""

# name -> (shape, kinds): "N" frames, "P" points; kinds are numpy dtype kinds accepted
REQUIRED: dict[str, tuple[tuple, str]] = {
    "time": (("N",), "fiu"), "joint_positions": (("N", N_SEGMENTS, 2), "fiu"), "theta": (("N", N_SEGMENTS), "fiu"),
    "ground_reaction": (("N", 3), "fiu"), "contact_point": (("N", 2), "fiu"), "joint_reactions": (("N", 6), "fiu"),
    "reaction_points": (("N", 3, 2), "fiu"), "support": (("N",), "iu"), "body_weight": ((), "fiu"),
    "segment_lengths": ((N_SEGMENTS,), "fiu"), "synthetic": ((), "biu"),
}
OPTIONAL: dict[str, tuple[tuple, str]] = {
    "format_version": ((), "iu"), "centre_of_mass": (("N", 2), "fiu"), "points": (("N", "P", 2), "fiu"),
    "point_names": (("P",), "U"), "measured_forces": (("N", len(SIDES), 3), "fiu"),
    "measured_points": (("N", len(SIDES), 2), "fiu"),
}
CHUNK = 10_000
"""Frames whose configuration is recomputed at once while writing (bounds the temporary centres of mass)."""
COMPRESS_MAX = 20_000
"""Longer records are written uncompressed (ZIP stored): deflating 10^6 frames (~1 GB) took 87 s, reading is
the same for the viewer (:func:`numpy.load` reads both), only the file is ~2-3x larger."""
TOGETHER = (("points", "point_names"), ("measured_forces", "measured_points"))
"""Optional arrays that come in pairs: one without the other is a broken file."""


def write_playback(model, sol, path, points: dict | None = None) -> Path:
    """Write the arrays the viewer needs (``jumper view``) to ``path``, atomically; returns the path.

    The centre of mass is ``sum_i m_i C_i / m`` over the 14 segments of the solved configuration. When the
    solution carries plates (``sol.extra["measured_feet"]``: each foot's (R_x, R_y, M_P) at its P), they are
    written with the positions of both points P.

    Parameters
    ----------
    model : JumperModel
        Gives the segment lengths drawn and the segment masses.
    sol : InverseDynamicsSolution
        The solution played.
    path : path
        The .npz file (its folder must exist).
    points : dict, optional
        The recorded base points drawn as dots: name -> (N, 2) [m] (NaN where a point is missing in a frame), as
        :func:`jumper.recordings.trial.load_points` and the synthesis give them.
    """
    n = sol.n_frames
    theta = np.empty((n, N_SEGMENTS))
    com = np.empty((n, 2))
    reaction = np.full((n, 3, 2), np.nan)
    measured = sol.extra.get("measured_feet")
    feet = np.empty((n, len(SIDES), 2)) if measured is not None else None
    time = sol.time if sol.time is not None else np.arange(n, dtype=float)

    def joint_positions():
        """Yield O (chunk, 14, 2) [m] a chunk at a time from one pass over q.

        Theta, the centre of mass, the reaction points and the feet's P are kept for the members written after
        it; C never exists whole (it is summed).
        """
        for a in range(0, n, CHUNK):
            rows = slice(a, min(a + CHUNK, n))
            O, theta[rows], C = sol.segment_positions(rows)
            com[rows] = (C * model.masses[:, None]).sum(1) / model.masses.sum()
            support, here = sol.support[rows], reaction[rows]
            for side in SIDES:
                on = support == Support.of_side(side)
                for k, j in enumerate(LEG_JOINTS[side]):
                    here[on, k] = O[on, j + 1]
            if feet is not None:
                feet[rows] = np.stack([point_position(model, O, theta[rows], LEG_SEGMENTS[s][2], model.contact_xy[s])
                                       for s in SIDES], axis=1)
            yield O

    # written in this order (the archive's member order); joint_positions fills the arrays of later members
    arrays = dict(format_version=lambda: np.int64(FORMAT_VERSION), time=lambda: np.asarray(time, dtype=float),
                  joint_positions=_Stream((n, N_SEGMENTS, 2), joint_positions), theta=lambda: theta,
                  ground_reaction=lambda: sol.ground_reaction, contact_point=lambda: sol.contact_point,
                  joint_reactions=lambda: sol.joint_reactions, reaction_points=lambda: reaction,
                  body_weight=lambda: np.float64(sol.body_weight),
                  segment_lengths=lambda: np.linalg.norm(distal_points(model), axis=1),
                  synthetic=lambda: np.bool_(sol.synthetic), support=lambda: np.asarray(sol.support),
                  centre_of_mass=lambda: com)
    if points is not None:
        columns, names = _checked_points(points, n)
        arrays["points"] = _Stream((n, len(columns), 2), lambda: (np.stack([c[a : a + CHUNK] for c in columns], axis=1)
                                                                  for a in range(0, n, CHUNK)))
        arrays["point_names"] = lambda: names
    if measured is not None:
        arrays["measured_forces"] = lambda: np.stack([np.asarray(measured[s], dtype=float) for s in SIDES], axis=1)
        arrays["measured_points"] = lambda: feet
    try:
        with atomic_open(path, "wb") as fh:
            _write_npz(fh, arrays, compressed=n <= COMPRESS_MAX)
    except OSError as exc:
        raise JumperError(f"{path}: cannot write the playback file ({exc.strerror or exc})") from None
    return Path(path)


@dataclass(frozen=True)
class _Stream:
    """A float64 array of ``shape`` written a block of rows at a time: ``chunks()`` yields its rows in order."""

    shape: tuple
    chunks: Callable[[], Iterable[np.ndarray]]


def _write_npz(fh, arrays: dict, compressed: bool) -> None:
    """Write ``arrays`` (name -> a function returning the array, or a :class:`_Stream`) as .npz to the file ``fh``.

    The layout of :func:`numpy.savez` (one ``<name>.npy`` member per array, ZIP64 for large ones), each array
    built only when it is written, so the long ones do not all exist at once; a stream's member is the .npy
    header of its shape (format 1.0, as :func:`numpy.lib.format.write_array` writes it) and then its rows'
    bytes, so the array never exists whole. Deflated when ``compressed``, else stored.
    """
    method = zipfile.ZIP_DEFLATED if compressed else zipfile.ZIP_STORED
    with zipfile.ZipFile(fh, mode="w", compression=method, allowZip64=True) as archive:
        for name, build in arrays.items():
            with archive.open(f"{name}.npy", mode="w", force_zip64=True) as member:
                if isinstance(build, _Stream):
                    np.lib.format.write_array_header_1_0(member, {"descr": "<f8", "fortran_order": False,
                                                                  "shape": tuple(build.shape)})
                    for block in build.chunks():
                        member.write(np.ascontiguousarray(block, dtype="<f8").tobytes())
                else:
                    np.lib.format.write_array(member, np.asanyarray(build()), allow_pickle=False)


def _checked_points(points: dict, n_frames: int) -> tuple[list[np.ndarray], np.ndarray]:
    """Return the base points as float arrays (N, 2) [m] and their names (P,); a wrong shape raises JumperError."""
    if not isinstance(points, dict) or not points:
        raise JumperError(f"points: expected a non-empty dict of name -> (N, 2) positions, got {type(points).__name__}")
    columns = []
    for name, xy in points.items():
        xy = np.asarray(xy, dtype=float)
        if xy.shape != (n_frames, 2):
            raise JumperError(f"points: '{name}' has shape {xy.shape}, expected ({n_frames}, 2) (x, y per frame)")
        columns.append(xy)
    return columns, np.asarray([str(k) for k in points], dtype=str)


def playback_path(result) -> Path:
    """Return the playback file of ``result``: the path itself if it is a file, else ``result/playback.npz``.

    Parameters
    ----------
    result : path
        A result folder or a playback file.
    """
    path = Path(result)
    return path if path.is_file() else path / FILE_NAME


def read_playback(result_dir) -> dict:
    """Read a playback file, every array checked; a missing, broken or foreign file raises :class:`JumperError`.

    The error names the file and the array (missing, of the wrong shape or type, non-finite time or body weight).
    A version 1 file gets ``format_version`` 1 and no ``centre_of_mass``.

    Parameters
    ----------
    result_dir : path
        A folder with ``playback.npz`` (written by ``jumper triple-jump`` or ``jumper analyze``), or the file.
    """
    path = playback_path(result_dir)
    if not path.is_file():
        raise JumperError(f"{path}: not found (a result folder of 'jumper triple-jump' or 'jumper analyze' has one)")
    try:
        data = np.load(path, allow_pickle=False)
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise JumperError(f"{path}: not a playback file (a single array, not an .npz archive)")
        with data:
            playback = {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
        raise JumperError(f"{path}: not a playback file ({type(exc).__name__}: {exc})") from None
    missing = [k for k in REQUIRED if k not in playback]
    if missing:
        raise JumperError(f"{path}: not a playback file (missing arrays: {', '.join(missing)})")
    sizes: dict[str, int] = {"N": len(np.atleast_1d(playback["time"]))}
    if "point_names" in playback:
        sizes["P"] = len(np.atleast_1d(playback["point_names"]))
    for name, (shape, kinds) in {**REQUIRED, **OPTIONAL}.items():
        if name in playback:
            _check_array(path, name, playback[name], shape, kinds, sizes)
    for pair in TOGETHER:
        if sum(k in playback for k in pair) == 1:
            raise JumperError(f"{path}: array '{pair[0]}' and '{pair[1]}' go together; only one is present")
    _check_values(path, playback)
    playback.setdefault("format_version", np.asarray(1, dtype=np.int64))
    return playback


def _check_array(path: Path, name: str, value: np.ndarray, shape: tuple, kinds: str, sizes: dict) -> None:
    """Raise JumperError unless ``value`` has ``shape`` (with the sizes of "N", "P") and a dtype kind in ``kinds``."""
    expected = tuple(sizes.get(s, s) if isinstance(s, str) else s for s in shape)
    if value.dtype.kind not in kinds:
        raise JumperError(f"{path}: array '{name}' has dtype {value.dtype}, expected "
                          f"{'text' if kinds == 'U' else 'numbers'}")
    if value.shape != expected:
        wanted = "(" + ", ".join(str(s) for s in expected) + ("," if len(expected) == 1 else "") + ")"
        raise JumperError(f"{path}: array '{name}' has shape {value.shape}, expected {wanted} "
                          f"(N = {sizes['N']} frames from 'time')")


def _check_values(path: Path, playback: dict) -> None:
    """Values the viewer relies on: frames, increasing finite time, positive weight and lengths, known codes."""
    t = playback["time"]
    if len(t) == 0:
        raise JumperError(f"{path}: array 'time' is empty (no frame to play)")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise JumperError(f"{path}: array 'time' is not finite and strictly increasing")
    if not (np.isfinite(playback["body_weight"]) and playback["body_weight"] > 0):
        raise JumperError(f"{path}: array 'body_weight' must be a positive number [N], got {playback['body_weight']}")
    lengths = playback["segment_lengths"]
    if not np.all(np.isfinite(lengths) & (lengths > 0)):
        raise JumperError(f"{path}: array 'segment_lengths' must be positive lengths [m]")
    if not np.isin(playback["support"], [s.value for s in Support]).all():
        raise JumperError(f"{path}: array 'support' holds codes other than {[int(s) for s in Support]}")
    version = int(playback.get("format_version", 1))
    if not 1 <= version <= FORMAT_VERSION:
        raise JumperError(f"{path}: array 'format_version' is {version}; this jumper reads versions 1 to "
                          f"{FORMAT_VERSION}")

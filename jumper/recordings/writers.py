"""Atomic writers: one file (:func:`atomic_open`), a whole folder (:func:`replace_folder`), rows of columns.

Text writers shared by results, marker and OpenSim storage files write rows of numeric and text columns.
"""

from __future__ import annotations

import contextlib
import csv
import ctypes
import errno
import io
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from jumper.errors import JumperError


@contextlib.contextmanager
def atomic_open(path, mode: str = "w", **kwargs):
    """Open ``path`` for writing through a temporary file beside it, renamed over ``path`` only on success.

    An interrupted or failed write leaves ``path`` as it was (absent or the previous version), never a file that
    looks complete. ``mode`` is "w" (text, UTF-8 unless ``encoding`` is given) or "wb".
    """
    path = Path(path)
    if "b" not in mode:
        kwargs.setdefault("encoding", "utf-8")
    fd, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    try:
        with os.fdopen(fd, mode, **kwargs) as fh:
            yield fh
        os.chmod(temporary, 0o644)  # mkstemp's 0600 would hide the result from other users
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
        raise


@contextlib.contextmanager
def replace_folder(folder):
    """Build the new content of ``folder`` in a sibling staging folder; on success it replaces ``folder`` whole.

    Yields the staging folder (``.<name>.<random>.partial`` beside ``folder``, made with mode 0755). When the
    block ends normally the staging folder takes the place of ``folder`` (absent, empty or holding an earlier
    result): on Linux by one ``renameat2(RENAME_EXCHANGE)``, so ``folder`` always holds the old content or the
    new, whole; elsewhere by two renames, between which ``folder`` is absent. The old content is then deleted. An
    error or interruption (KeyboardInterrupt) in the block deletes the staging folder and leaves ``folder`` as
    it was. Only a killed process (SIGKILL, power loss) leaves the staging folder behind, under its dotted
    ``.partial`` name. A symbolic link is followed: the folder it points to is replaced, the link stays. Whether
    ``folder`` may be replaced is the caller's rule (e.g.
    :func:`jumper.output.recording.check_out_folder`).

    Parameters
    ----------
    folder : path
        The folder to replace; its parent is made if absent.
    """
    folder = Path(folder)
    if folder.is_symlink():  # a link to the output folder: the folder it points to is replaced, the link stays
        folder = folder.resolve()
    if folder.exists() and not folder.is_dir():
        raise JumperError(f"{folder}: is a file, not a folder (an output folder is needed)")
    try:
        folder.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", suffix=".partial", dir=folder.parent))
    except OSError as exc:
        raise JumperError(f"{folder}: cannot create the output folder ({exc.strerror or exc})") from None
    try:
        os.chmod(staging, 0o755)  # mkdtemp's 0700 would hide the result from other users
        yield staging
        _swap_in(staging, folder)
    finally:
        shutil.rmtree(staging, ignore_errors=True)  # the staging folder, or after the swap the old content


def _swap_in(staging: Path, folder: Path) -> None:
    """Put ``staging`` at ``folder``: rename onto an absent or empty folder, else exchange (or two renames)."""
    try:
        os.rename(staging, folder)  # POSIX: succeeds when folder is absent or an empty directory
        return
    except OSError as exc:
        if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
            raise JumperError(f"{folder}: cannot replace the output folder ({exc.strerror or exc})") from None
    if _exchange(staging, folder):
        return
    old = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", suffix=".old", dir=folder.parent))
    try:
        os.replace(folder, old / folder.name)
        try:
            os.rename(staging, folder)
        except OSError:
            with contextlib.suppress(OSError):  # put the previous result back where it was
                os.rename(old / folder.name, folder)
            raise
    except OSError as exc:  # another run moved or filled the folder in between
        raise JumperError(f"{folder}: cannot replace the output folder ({exc.strerror or exc}); is another run "
                          "writing it?") from None
    finally:
        shutil.rmtree(old, ignore_errors=True)  # the previous result, once replaced


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths in one step (Linux ``renameat2`` with RENAME_EXCHANGE); False where the system cannot."""
    function = getattr(ctypes.CDLL(None, use_errno=True), "renameat2", None)
    if function is None:
        return False
    at_fdcwd, rename_exchange = -100, 2
    if function(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP):  # a file system or kernel without the exchange
        return False
    raise JumperError(f"{b}: cannot replace the output folder ({os.strerror(code)})")


def write_text(path, text: str) -> Path:
    """Write UTF-8 text to ``path`` atomically (:func:`atomic_open`); returns the path.

    Parameters
    ----------
    path : path
        The file.
    text : str
        Its whole content.
    """
    with atomic_open(path) as fh:
        fh.write(text)
    return Path(path)


def number_fields(values, number: str = "%.9g", cache: dict | None = None) -> list[str]:
    """Text of each value of a block of numbers: printf ``number``, an empty field where NaN.

    ``values`` (n,) float; returns n strings. With ``cache`` (a dict the caller clears between blocks), a block
    whose bytes equal one formatted before gets the same list back (equal bytes are equal numbers, so equal
    text): a table whose columns repeat one another (a leg's copy of the supporting leg's forces, a column of NaN
    only) formats each distinct block once. Do not modify the returned list in place.

    Parameters
    ----------
    values : array (n,)
        The numbers (converted to float64).
    number : str
        printf format of one number, e.g. ``%.9g``.
    cache : dict, optional
        Block bytes -> its strings, shared between the columns of one block.
    """
    values = np.ascontiguousarray(values, dtype=float)
    key = (number, values.tobytes())
    if cache is not None and key in cache:
        return cache[key]
    missing = np.isnan(values)
    if missing.all():
        out = [""] * len(values)
    else:
        out = list(map(number.__mod__, values.tolist()))
        for k in np.flatnonzero(missing).tolist():
            out[k] = ""
    if cache is not None:
        cache[key] = out
    return out


def write_rows(fh, columns: list[np.ndarray], sep: str, number: str | list[str] = "%.9g",
               block: int = 10_000) -> None:
    """Write N rows of ``columns`` (each (N,)) to the open text file ``fh``, one line per row.

    Numbers are written with ``number`` (one printf format, or one per column); text columns (dtype kind O, U, S)
    are quoted as the csv module would. One format string per row and the columns turned into Python lists a block
    at a time (faster than a csv.writer fed per-value strings; docs/benchmarks.md).
    """
    text = [np.asarray(c).dtype.kind in "OUS" for c in columns]
    formats = [number] * len(columns) if isinstance(number, str) else list(number)
    fmt = sep.join("%s" if t else f for t, f in zip(text, formats, strict=True)) + "\n"
    quoted: dict[str, str] = {}

    def quote(value) -> str:
        if value not in quoted:
            buffer = io.StringIO()
            csv.writer(buffer, lineterminator="").writerow([value])
            quoted[value] = buffer.getvalue()
        return quoted[value]

    n = len(columns[0]) if columns else 0
    for start in range(0, n, block):
        parts = [[quote(v) for v in c[start : start + block]] if t
                 else np.asarray(c[start : start + block], dtype=float).tolist()
                 for c, t in zip(columns, text, strict=True)]
        fh.write("".join(fmt % row for row in zip(*parts, strict=True)))


def write_storage(path, names: list[str], columns: list[np.ndarray], *, name: str | None = None,
                  in_degrees: bool = False, comment: str | None = None, number: str = "%.9g") -> Path:
    """Write an OpenSim storage file (.sto / .mot, version 1, tab-separated): header, column names, rows.

    Parameters
    ----------
    names : column labels, the first usually ``time``; columns : one (N,) numeric array per label
    name : first header line (default: the file's stem); comment : an optional ``comment=`` header line
    number : printf format of the values (``%.15g`` where a peer must read back the exact doubles)
    """
    path = Path(path)
    with atomic_open(path) as fh:
        fh.write(f"{name or path.stem}\nversion=1\nnRows={len(columns[0]) if columns else 0}\n"
                 f"nColumns={len(names)}\ninDegrees={'yes' if in_degrees else 'no'}\n")
        if comment:
            fh.write(f"comment={comment}\n")
        fh.write("endheader\n" + "\t".join(names) + "\n")
        write_rows(fh, [np.asarray(c, dtype=float) for c in columns], "\t", number)
    return path

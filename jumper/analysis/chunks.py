"""Long inputs in bounded memory: cutting N frames into chunks and solving them in order, on threads if asked.

Every frame of the inverse dynamics is independent, so a chunked run equals one call on the whole arrays. Threads
start only when the caller asks for more than one worker (library calls have no side effects by default).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable
from concurrent.futures import ThreadPoolExecutor

from jumper.errors import JumperError

CHUNK = 10_000
"""Frames processed at once: longer inputs are cut into chunks so that working memory stays bounded."""
PARALLEL_MIN = 4_000
"""With several workers, inputs of at least this many frames (and at most CHUNK) are split into one chunk per
worker; shorter ones are not worth a thread."""

BLOCK = 2048
"""Frames the per-frame stages (Eq. 15, muscle paths, joint reactions) take at once inside a chunk: their dozens of
(N, 14, 2) and (N, 9) work arrays then stay in the processor's cache (from ~4000 frames on they do not, and a frame
costs 1.5-2x more). Frames are independent, so the blocks give the same bits as one pass."""

Progress = Callable[[int, int], None]
"""``progress(frames_done, frames_total)``, called after each chunk is stored."""


def chunk_size(n: int, workers: int = 1) -> int:
    """Frames per chunk for N frames: CHUNK for longer inputs, one chunk per worker from PARALLEL_MIN on, else N."""
    if n > CHUNK:
        return CHUNK
    if workers > 1 and n >= PARALLEL_MIN:
        return -(-n // workers)
    return n


def blocks(n: int, size: int | None = None) -> list[tuple[int, int]]:
    """(start, stop) of the fewest blocks of at most ``size`` frames covering 0..N, of equal size to one frame.

    Parameters
    ----------
    n : int
        Number of frames N.
    size : int, optional
        Largest block (default :data:`BLOCK`).
    """
    count = max(1, -(-n // (size or BLOCK)))
    edges = [n * k // count for k in range(count + 1)]
    return list(zip(edges[:-1], edges[1:], strict=True))


def check_workers(workers) -> int:
    """Return ``workers`` checked to be an int in 1..64, else raise :class:`JumperError` naming the value."""
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 64:
        raise JumperError(f"workers must be a whole number between 1 and 64, got {workers!r}")
    return workers


def run_chunks(n: int, chunks: Iterable[tuple], solve: Callable, store: Callable, workers: int = 1,
               progress: Progress | None = None) -> None:
    """Solve ``chunks`` (start, stop, *arrays) covering frames 0..N in order and hand each result to ``store``.

    Parameters
    ----------
    n : int
        Number of frames N the chunks must cover.
    chunks : iterable of tuple
        ``(start, stop, *arrays)``; ``solve(start, stop, *arrays)`` returns what ``store(start, stop, result)``
        receives, in frame order.
    solve, store : callable
        The work per chunk and where its result goes.
    workers : int
        Threads solving chunks side by side (at most ``workers`` chunks in flight); 1 solves in this thread.
    progress : callable, optional
        ``progress(frames_done, n)`` after each stored chunk.
    """
    workers = check_workers(workers)
    done = 0

    def in_order():
        nonlocal done
        for start, stop, *arrays in chunks:
            if start != done:
                raise JumperError(f"chunks must cover the frames in order: expected frame {done}, got {start}")
            done = stop
            yield start, stop, arrays

    def solved(start, stop, arrays):
        try:
            return start, stop, solve(start, stop, *arrays)
        except JumperError as exc:  # frame numbers in the message count from the chunk's first frame
            raise JumperError(f"chunk of frames {start}-{stop - 1} (frame numbers below count from {start}): "
                              f"{exc}") from None

    def keep(start, stop, result):
        store(start, stop, result)
        if progress is not None:
            progress(stop, n)

    if workers == 1:
        for chunk in in_order():
            keep(*solved(*chunk))
    else:
        with ThreadPoolExecutor(workers) as pool:
            pending: deque = deque()
            for chunk in in_order():
                pending.append(pool.submit(solved, *chunk))
                if len(pending) >= workers:
                    keep(*pending.popleft().result())
            while pending:
                keep(*pending.popleft().result())
    if done != n:
        raise JumperError(f"chunks covered {done} of {n} frames")

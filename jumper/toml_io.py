"""Reading the project's TOML data files with errors that name the file."""

from __future__ import annotations

import tomllib
from pathlib import Path

from jumper.errors import JumperError


def read_toml(path: str | Path, what: str) -> dict:
    """Parse a TOML file; ``what`` names the kind of file in the error messages."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise JumperError(f"{path}: cannot read {what} ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise JumperError(f"{path}: not valid TOML ({exc})") from None

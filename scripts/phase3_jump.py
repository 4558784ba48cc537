"""Phase 3 (jump) of the SYNTHETIC triple jump: markers -> filter -> determinate -> muscles -> joint reactions."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _phase import main  # noqa: E402

if __name__ == "__main__":
    main("jump")

"""How every experiment writes its JSON result: strict JSON (NaN and infinity refused),
written atomically (tactile_common.atomic_io), so a run killed while writing leaves the
previous result whole."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from tactile_common.atomic_io import atomic_write


def write_json(out: Path, name: str, result: dict[str, Any]) -> Path:
    """``<out>/<name>.json``, indented one space; returns its path."""
    path = out / f"{name}.json"
    atomic_write(path, (json.dumps(result, indent=1, allow_nan=False) + "\n").encode())
    return path

"""Rewrite the build-host paths that the ros-jazzy-* wheels hard-code in their CMake files.

The wheels were built under /opt/python/cp311-cp311; their exported CMake targets name that
interpreter's include dir and site-packages, which do not exist here, so CMake refuses the
imported targets. Rewriting both prefixes to this venv's own paths is idempotent.
"""

from __future__ import annotations

import sys
import sysconfig
from pathlib import Path

BUILD_HOST_INCLUDE = "/opt/python/cp311-cp311/include/python3.11"
BUILD_HOST_SITE = "/opt/python/cp311-cp311/lib/python3.11/site-packages"


def fix(prefix: Path) -> int:
    """Rewrite every CMake file under prefix/share; returns how many files changed."""
    include = sysconfig.get_paths()["include"]
    site = sysconfig.get_paths()["purelib"]
    changed = 0
    for path in sorted((prefix / "share").glob("*/cmake/*.cmake")):
        text = path.read_text(encoding="utf-8")
        new = text.replace(BUILD_HOST_INCLUDE, include).replace(BUILD_HOST_SITE, site)
        if new != text:
            tmp = path.with_suffix(path.suffix + ".tmp")
            tmp.write_text(new, encoding="utf-8")
            tmp.replace(path)
            changed += 1
    return changed


def main() -> int:
    prefix = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(sys.prefix)
    print(f"fix_ros_wheels: rewrote {fix(prefix)} CMake file(s) under {prefix}/share")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

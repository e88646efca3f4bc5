"""`make bench`: every performance figure of the project beside its peer or floor.

Importing it pins OpenBLAS to one thread unless the caller chose (on 2 cores the learners'
small matrices run 5-10x faster so; the peers get the same) and puts the checkout's library
packages first on sys.path (not tactile_bringup: the installed nodes are the ones started).
"""

import os
import sys
from pathlib import Path

BLAS_THREADS_FROM_USER = os.environ.get("OPENBLAS_NUM_THREADS")
"""OPENBLAS_NUM_THREADS as the caller set it (None: unset); node processes get this back."""

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

_SRC = Path(__file__).resolve().parents[1] / "src"
for _pkg in ("tactile_common", "biotac_driver_sim", "texture_features", "transfer_learner"):
    if str(_SRC / _pkg) not in sys.path:
        sys.path.insert(0, str(_SRC / _pkg))

"""`make bench`: every performance figure of the project beside its peer or floor.

Importing the package pins OpenBLAS to one thread unless the caller chose otherwise:
on this project's 2-core machines the small matrices of the learners run 5-10x
faster without BLAS threading, and the peers (scikit-learn) get the same setting.
It must happen before numpy is first imported, hence here.
"""

import os

BLAS_THREADS_FROM_USER = os.environ.get("OPENBLAS_NUM_THREADS")
"""OPENBLAS_NUM_THREADS as the caller set it (None: unset); node processes get this back."""

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

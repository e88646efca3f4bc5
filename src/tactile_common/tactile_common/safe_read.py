"""Bounded reads of files a caller names, so no path can block, exhaust memory or mislead.

A request may name any path: a FIFO (whose ``open`` blocks until a writer appears), a
device, a directory, a huge file, or a small npz whose members inflate to gigabytes. These
helpers open without blocking, accept regular files only, check the size before reading,
and check an npz's uncompressed member sizes before inflating any of them. Each refusal is
a :class:`FileRefusedError` whose message names the file and what is wrong with it.
"""

from __future__ import annotations

import io
import math
import os
import stat
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

NPY_MAGIC = b"\x93NUMPY"
ZIP_MAGIC = b"PK\x03\x04"


class FileRefusedError(ValueError):
    """A named file is not one this reader will read (kind, size, format)."""


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISSOCK, "a socket"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device")):
        if test(mode):
            return name
    return "not a regular file"


def read_regular_file(path: str | Path, max_bytes: int) -> bytes:
    """The bytes of a regular file of at most ``max_bytes``; anything else is refused.

    The file is opened with O_NONBLOCK, so naming a FIFO fails at once instead of waiting
    for a writer; its type and size are checked on the open descriptor (no race with a
    rename between check and read).
    """
    p = Path(path)
    try:
        fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise FileRefusedError(f"{p}: no such file") from None
    except IsADirectoryError:
        raise FileRefusedError(f"{p} is a directory, not a file") from None
    except OSError as exc:
        raise FileRefusedError(f"{p}: cannot open: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise FileRefusedError(f"{p} is {_kind(info.st_mode)}; only regular files are read")
        if info.st_size == 0:
            raise FileRefusedError(f"{p} is empty")
        if info.st_size > max_bytes:
            raise FileRefusedError(
                f"{p} is {info.st_size} bytes, more than the {max_bytes} bytes accepted")
        chunks: list[bytes] = []
        remaining = info.st_size
        while remaining > 0:
            chunk = os.read(fd, min(remaining, 1 << 20))
            if not chunk:
                break
            chunks.append(chunk)
            remaining -= len(chunk)
        data = b"".join(chunks)
    except OSError as exc:
        raise FileRefusedError(f"{p}: cannot read: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    if len(data) != info.st_size:
        raise FileRefusedError(f"{p} changed size while it was read")
    return data


def load_npz_bytes(data: bytes, name: str, max_uncompressed: int) -> dict[str, NDArray[Any]]:
    """Every array of an npz held in memory, after checking the sizes its members inflate to.

    ``name`` is how messages call the file. An ``.npy`` file, a non-zip file, a member that
    is not an ``.npy`` array, object arrays (pickle) and archives whose members add up to
    more than ``max_uncompressed`` bytes are refused before anything is inflated.
    """
    if data.startswith(NPY_MAGIC):
        raise FileRefusedError(f"{name} is a single .npy array, not an .npz archive")
    if not data.startswith(ZIP_MAGIC):
        raise FileRefusedError(f"{name} is not an .npz archive (no zip header)")
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
    except (zipfile.BadZipFile, OSError, ValueError) as exc:
        raise FileRefusedError(f"{name} is not a readable .npz archive: {exc}") from None
    with archive:
        infos = archive.infolist()
        total = sum(i.file_size for i in infos)
        if total > max_uncompressed:
            raise FileRefusedError(
                f"{name} inflates to {total} bytes, more than the {max_uncompressed} "
                "bytes accepted")
        bad = [i.filename for i in infos if not i.filename.endswith(".npy")]
        if bad:
            raise FileRefusedError(f"{name} holds members that are not arrays: {bad}")
        arrays: dict[str, NDArray[Any]] = {}
        for info in infos:
            try:
                with archive.open(info) as member:
                    raw = member.read(info.file_size + 1)
                if len(raw) != info.file_size:
                    raise FileRefusedError(f"{name}: member {info.filename} has the wrong size")
                _check_npy_header(raw, f"{name}: member {info.filename}")
                arrays[info.filename[:-4]] = np.load(io.BytesIO(raw), allow_pickle=False)
            except FileRefusedError:
                raise
            except (ValueError, OSError, EOFError, zipfile.BadZipFile, KeyError,
                    MemoryError) as exc:
                raise FileRefusedError(
                    f"{name}: member {info.filename} is not a plain array: {exc}") from None
    return arrays


def _check_npy_header(raw: bytes, what: str) -> None:
    """Refuse an ``.npy`` member whose header declares more (or less) data than it holds.

    numpy allocates the array its header declares before reading the data, so a few
    bytes claiming shape (10**12,) would otherwise ask for terabytes.
    """
    fp = io.BytesIO(raw)
    try:
        version = np.lib.format.read_magic(fp)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(fp)
        elif version == (2, 0):
            shape, _, dtype = np.lib.format.read_array_header_2_0(fp)
        else:
            raise FileRefusedError(f"{what} is an .npy version {version} array, not read here")
    except FileRefusedError:
        raise
    except (ValueError, OSError, EOFError, TypeError, SyntaxError) as exc:
        raise FileRefusedError(f"{what} has no valid .npy header: {exc}") from None
    if dtype.hasobject:
        raise FileRefusedError(f"{what} holds Python objects (pickle), which are not read")
    declared = math.prod(int(d) for d in shape) * dtype.itemsize
    held = len(raw) - fp.tell()
    if declared != held:
        raise FileRefusedError(
            f"{what} declares {declared} bytes of data ({dtype} {tuple(shape)}) but holds {held}")


def load_npz_file(
    path: str | Path, max_bytes: int, max_uncompressed: int
) -> dict[str, NDArray[Any]]:
    """Every array of an npz file, via :func:`read_regular_file` and :func:`load_npz_bytes`."""
    return load_npz_bytes(read_regular_file(path, max_bytes), str(path), max_uncompressed)

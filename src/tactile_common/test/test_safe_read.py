"""Bounded reads of caller-named files: only regular files, sizes checked before reading."""

from __future__ import annotations

import io
import os
import threading
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pytest
from tactile_common.safe_read import (
    FileRefusedError,
    load_npz_bytes,
    load_npz_file,
    read_regular_file,
)


def npz_bytes(**arrays: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def deflated_zeros_npz(n_bytes: int) -> bytes:
    """An npz whose one float64 member inflates to ``n_bytes`` (written in chunks)."""
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (n_bytes // 8,)})
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as archive, \
            archive.open("values.npy", "w", force_zip64=True) as member:
        member.write(header.getvalue())
        chunk = bytes(1 << 20)
        left = (n_bytes // 8) * 8
        while left > 0:
            member.write(chunk[: min(left, len(chunk))])
            left -= len(chunk)
    return buf.getvalue()


def test_regular_file_is_read_whole(tmp_path: Path) -> None:
    path = tmp_path / "data.bin"
    path.write_bytes(b"abc" * 1000)
    assert read_regular_file(path, 3000) == b"abc" * 1000


def test_fifo_is_refused_at_once_without_a_writer(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.npz"
    os.mkfifo(fifo)
    outcome: list[BaseException] = []

    def read() -> None:
        try:
            read_regular_file(fifo, 1 << 20)
        except BaseException as exc:
            outcome.append(exc)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    reader.join(10.0)
    if reader.is_alive():  # a blocking open: unblock it so the thread ends
        with open(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK), "wb"):
            pass
        pytest.fail("reading a FIFO blocked waiting for a writer")
    assert len(outcome) == 1 and isinstance(outcome[0], FileRefusedError)
    assert "FIFO" in str(outcome[0]) and str(fifo) in str(outcome[0])


@pytest.mark.parametrize(("make", "words"), [
    (lambda p: p.mkdir(), "directory"),
    (lambda p: p.write_bytes(b""), "empty"),
    (lambda p: None, "no such file"),
])
def test_other_paths_are_refused_with_the_reason(tmp_path: Path, make, words: str) -> None:
    path = tmp_path / "named.npz"
    make(path)
    with pytest.raises(FileRefusedError, match=words) as info:
        read_regular_file(path, 1 << 20)
    assert str(path) in str(info.value)


def test_character_device_is_refused() -> None:
    with pytest.raises(FileRefusedError, match="character device"):
        read_regular_file("/dev/null", 1 << 20)


def test_oversized_file_is_refused_before_reading(tmp_path: Path) -> None:
    path = tmp_path / "big.npz"
    path.write_bytes(bytes(5000))
    with pytest.raises(FileRefusedError, match="5000 bytes, more than the 4096"):
        read_regular_file(path, 4096)


def test_npz_round_trip_keeps_every_array() -> None:
    out = load_npz_bytes(npz_bytes(a=np.arange(3.0), s=np.array(["x", "yy"])), "t.npz", 1 << 20)
    np.testing.assert_array_equal(out["a"], [0.0, 1.0, 2.0])
    assert out["s"].tolist() == ["x", "yy"]


def test_file_variant_reads_and_checks(tmp_path: Path) -> None:
    path = tmp_path / "t.npz"
    path.write_bytes(npz_bytes(a=np.ones(4)))
    assert load_npz_file(path, 1 << 20, 1 << 20)["a"].shape == (4,)


def test_deflated_npz_is_refused_before_inflating() -> None:
    data = deflated_zeros_npz(64 * 1024 * 1024)
    assert len(data) < 1024 * 1024  # small on disk
    tracemalloc.start()
    try:
        with pytest.raises(FileRefusedError, match="inflates to 67108992 bytes, more than"):
            load_npz_bytes(data, "bomb.npz", 8 * 1024 * 1024)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 4 * 1024 * 1024  # nothing was inflated


def test_member_whose_header_claims_more_data_than_it_holds_is_refused() -> None:
    # numpy allocates what the header declares before reading: 8 TB from 200 bytes.
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (10**12,)})
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as archive:
        archive.writestr("values.npy", header.getvalue() + bytes(80))
    with pytest.raises(FileRefusedError, match="declares 8000000000000 bytes"):
        load_npz_bytes(buf.getvalue(), "liar.npz", 1 << 20)


@pytest.mark.parametrize(("data", "words"), [
    (b"\x93NUMPY" + bytes(100), r"single \.npy array"),
    (b"not a zip at all", "no zip header"),
    (b"PK\x03\x04" + bytes(40), r"not a readable \.npz"),
])
def test_non_npz_bytes_are_refused(data: bytes, words: str) -> None:
    with pytest.raises(FileRefusedError, match=words):
        load_npz_bytes(data, "x.npz", 1 << 20)


def test_npy_file_is_named_as_such(tmp_path: Path) -> None:
    path = tmp_path / "values.npy"
    np.save(path, np.ones((3, 2)))
    with pytest.raises(FileRefusedError, match=r"single \.npy array, not an \.npz"):
        load_npz_file(path, 1 << 20, 1 << 20)


def test_object_arrays_and_foreign_members_are_refused() -> None:
    with pytest.raises(FileRefusedError, match="Python objects"):
        load_npz_bytes(npz_bytes(a=np.array([1, None], dtype=object)), "o.npz", 1 << 20)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as archive:
        archive.writestr("readme.txt", "hello")
    with pytest.raises(FileRefusedError, match="not arrays"):
        load_npz_bytes(buf.getvalue(), "z.npz", 1 << 20)

"""DescriptorTable.load refuses anything but a table save() writes, naming file and problem."""

from __future__ import annotations

import io
import os
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from texture_features.errors import SourceFormatError
from texture_features.table import DescriptorTable

NAMES = ("a", "b", "c")


def table(n: int = 4) -> DescriptorTable:
    return DescriptorTable.from_rows(np.arange(n * 3).reshape(n, 3), NAMES,
                                     [f"l{i % 2}" for i in range(n)], "s", fingers="ff")


def arrays(n: int = 4) -> dict[str, Any]:
    t = table(n)
    return {
        "values": t.values, "names": np.array(t.names), "blocks": np.array(t.blocks),
        "labels": np.array(t.labels), "trial_ids": t.trial_ids,
        "fingers": np.array(t.fingers), "missing_fraction": t.missing_fraction,
        "sources": np.array(t.sources),
    }


def write(tmp_path: Path, **changes: Any) -> Path:
    content = arrays()
    for key, value in changes.items():
        if value is None:
            del content[key]
        else:
            content[key] = value
    path = tmp_path / "table.npz"
    np.savez(path, **content)
    return path


def refused(path: Path | str, **limits: int) -> str:
    with pytest.raises(SourceFormatError) as info:
        DescriptorTable.load(path, **limits)
    message = str(info.value)
    assert str(path) in message
    assert "internal error" not in message
    return message


def test_saved_table_loads_back(tmp_path: Path) -> None:
    back = DescriptorTable.load(table().save(tmp_path / "t.npz"))
    np.testing.assert_array_equal(back.values, table().values)
    assert back.names == NAMES and back.labels == table().labels


def test_rows_from_elsewhere_get_whole_windows_numbered_ids_and_one_block_per_name(
        tmp_path: Path) -> None:
    t = table(3)
    assert t.blocks == NAMES and t.fingers == ("ff",) * 3 and t.sources == ("s",) * 3
    np.testing.assert_array_equal(t.trial_ids, [0, 1, 2])
    np.testing.assert_array_equal(t.missing_fraction, np.zeros(3))
    given = DescriptorTable.from_rows(np.zeros((2, 3)), NAMES, ["x", "y"], "s",
                                      blocks=("p", "p", "q"), trial_ids=[7, 9])
    back = DescriptorTable.load(given.save(tmp_path / "given.npz"))
    assert back.blocks == ("p", "p", "q") and back.fingers == ("ff,mf",) * 2
    np.testing.assert_array_equal(back.trial_ids, [7, 9])
    with pytest.raises(SourceFormatError, match="labels has 1 entries"):
        DescriptorTable.from_rows(np.zeros((2, 3)), NAMES, ["x"], "s")
    with pytest.raises(SourceFormatError, match="expected a matrix"):
        DescriptorTable.from_rows(np.zeros(3), NAMES, [], "s")


def test_three_dimensional_values_are_refused_not_reshaped(tmp_path: Path) -> None:
    path = write(tmp_path, values=np.zeros((2, 2, 3)))
    message = refused(path)
    assert "(2, 2, 3)" in message and "3 names" in message


def test_names_and_values_count_mismatch_is_refused(tmp_path: Path) -> None:
    message = refused(write(tmp_path, values=np.zeros((4, 5))))
    assert "(4, 5)" in message and "3 names" in message


@pytest.mark.parametrize(("key", "value", "words"), [
    ("values", np.array([["x", "y", "z"]] * 4), "expected numbers"),
    ("labels", np.arange(4), "expected a vector of strings"),
    ("trial_ids", np.zeros(4), "expected integers"),
    ("missing_fraction", np.zeros(3), "one entry per trial"),
    ("sources", np.array(["s"] * 5), "one per trial"),
    ("blocks", np.array(["x"]), "one per name"),
    ("values", np.full((4, 3), np.nan), "NaN or infinite"),
])
def test_wrong_kinds_and_lengths_are_refused(tmp_path: Path, key: str, value: Any,
                                             words: str) -> None:
    message = refused(write(tmp_path, **{key: value}))
    assert words in message and key in message


def test_missing_arrays_are_named(tmp_path: Path) -> None:
    message = refused(write(tmp_path, labels=None, sources=None))
    assert "missing array(s) labels, sources" in message


def test_files_that_are_not_tables_are_refused_clearly(tmp_path: Path) -> None:
    assert "character device" in refused("/dev/null")
    empty = tmp_path / "empty.npz"
    empty.write_bytes(b"")
    assert "empty" in refused(empty)
    npy = tmp_path / "values.npy"
    np.save(npy, np.zeros((4, 3)))
    assert ".npy array, not an .npz" in refused(npy)
    text = tmp_path / "notes.npz"
    text.write_text("hello")
    assert "not an .npz" in refused(text)
    assert "directory" in refused(tmp_path)
    assert "no such file" in refused(tmp_path / "absent.npz")


def test_fifo_is_refused_without_blocking(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.npz"
    os.mkfifo(fifo)
    stop = threading.Event()

    def unblock() -> None:
        """Open the writing end once a reader waits, so a blocking open cannot hang the test."""
        while not stop.wait(0.2):
            try:
                fd = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
            except OSError:  # no reader yet
                continue
            os.close(fd)
            return

    helper = threading.Thread(target=unblock, daemon=True)
    helper.start()
    try:
        assert "FIFO" in refused(fifo)
    finally:
        stop.set()
        helper.join(5.0)


def test_oversized_and_inflating_files_are_refused_before_reading(tmp_path: Path) -> None:
    path = table().save(tmp_path / "t.npz")
    assert "more than the 100 bytes accepted" in refused(path, max_bytes=100)
    buf = io.BytesIO()
    np.savez_compressed(buf, **{**arrays(), "values": np.zeros((100_000, 3))})
    bomb = tmp_path / "bomb.npz"
    bomb.write_bytes(buf.getvalue())
    assert bomb.stat().st_size < 100_000
    assert "inflates to" in refused(bomb, max_uncompressed=1_000_000)

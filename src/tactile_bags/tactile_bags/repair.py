"""Repair the bag of a killed recorder: what ``ros2 bag reindex`` does, for rosbags bags.

A recorder writes metadata.yaml only when it closes the bag, so a killed one leaves a
storage file without it, and no rosbag2 reader opens the bag. ``bag_reindex BAG`` finishes
the storage file the way its format's own recovery does and rebuilds metadata.yaml from
what the file holds:

- sqlite3: SQLite's crash recovery (the write-ahead log or rollback journal the kill left)
  keeps every committed transaction and drops the one open at the kill; the log is then
  folded into the .db3 file.
- MCAP: the file ends at the kill, possibly inside a record, and has no summary or footer.
  The bytes of an incomplete last record are moved to ``<file>.torn-tail`` (kept, never
  deleted), and a data-end record and a footer without summary are appended, so every
  MCAP reader opens the file by scanning it.

An existing metadata.yaml is never replaced unless ``--force`` is given, and then the old
one is kept beside it as metadata.yaml.bak (or .bak1, ...). The new one is written to a
temporary file, synced and renamed into place.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sqlite3
import stat
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from io import StringIO
from pathlib import Path
from typing import Any, Final

from rosbags.interfaces import ConnectionExtRosbag2
from rosbags.rosbag2 import Reader, ReaderError
from rosbags.rosbag2.metadata import dump_qos_v9
from ruamel.yaml import YAML
from tactile_common.atomic_io import atomic_write
from tactile_common.typestore import tactile_typestore

from tactile_bags.bags import STORAGE_SUFFIXES, STORAGES, BagError, storage_files

_MCAP_MAGIC: Final[bytes] = b"\x89MCAP0\r\n"
_OP_HEADER, _OP_FOOTER, _OP_DATA_END = 0x01, 0x02, 0x0F
_SQLITE_MAGIC: Final[bytes] = b"SQLite format 3\x00"


@dataclass(frozen=True)
class Reindexed:
    """What bag_reindex did: the metadata it wrote and how each storage file was finished."""

    bag: Path
    storage: str
    message_count: int
    topic_counts: dict[str, int]
    duration_s: float
    notes: tuple[str, ...]
    backup: Path | None


def _regular(path: Path) -> None:
    mode = path.stat().st_mode
    if not stat.S_ISREG(mode):
        raise BagError(f"{path} is not a regular file; bag_reindex reads only regular files")


def _recover_sqlite(db: Path) -> str:
    """Run SQLite's crash recovery on a .db3 and fold its log into the file."""
    _regular(db)
    with db.open("rb") as fh:
        if fh.read(len(_SQLITE_MAGIC)) != _SQLITE_MAGIC:
            raise BagError(f"{db} is not an SQLite database (empty or damaged header)")
    wal = Path(f"{db}-wal")
    journal = Path(f"{db}-journal")
    leftover = [p.name for p in (wal, journal) if p.exists()]
    try:
        con = sqlite3.connect(db, timeout=1.0)
        try:
            check = con.execute("PRAGMA quick_check").fetchone()
            if check is None or check[0] != "ok":
                raise BagError(f"{db} is damaged (SQLite quick_check: {check}); not reindexed")
            con.execute("PRAGMA wal_checkpoint(TRUNCATE)")
            con.execute("PRAGMA journal_mode=DELETE")
        finally:
            con.close()
    except sqlite3.Error as exc:
        raise BagError(f"cannot recover {db}: {exc}") from exc
    if leftover:
        return f"{db.name}: SQLite recovered it from {', '.join(leftover)}"
    return f"{db.name}: closed cleanly"


def _mcap_records_end(fh: Any, size: int) -> tuple[int, bool]:
    """Offset after the last complete record of the data section, and whether the file
    already ends properly (a data-end record or footer follows)."""
    fh.seek(len(_MCAP_MAGIC))
    pos = len(_MCAP_MAGIC)
    while True:
        head = fh.read(9)
        if len(head) < 9:
            return pos, False
        op = head[0]
        length = int.from_bytes(head[1:], "little")
        end = pos + 9 + length
        if end > size:
            return pos, False
        if op in (_OP_DATA_END, _OP_FOOTER):
            return (end if op == _OP_DATA_END else pos), True
        fh.seek(end)
        pos = end


def _finish_mcap(path: Path) -> str:
    """Give an MCAP file cut by a kill a data end and footer (no summary)."""
    _regular(path)
    size = path.stat().st_size
    with path.open("rb") as fh:
        if fh.read(len(_MCAP_MAGIC)) != _MCAP_MAGIC or fh.read(1) != bytes([_OP_HEADER]):
            raise BagError(f"{path} is not an MCAP file (empty or no MCAP header: the "
                           "recorder was killed before it wrote anything)")
        if size >= 37:
            fh.seek(size - len(_MCAP_MAGIC))
            if fh.read() == _MCAP_MAGIC:
                return f"{path.name}: closed cleanly"
        end, has_data_end = _mcap_records_end(fh, size)
        fh.seek(end)
        tail = fh.read()
    notes = []
    if tail:
        keep = _free_name(path.with_name(f"{path.name}.torn-tail"))
        with keep.open("xb") as out:
            out.write(tail)
            out.flush()
            os.fsync(out.fileno())
        notes.append(f"the {len(tail)} bytes of its incomplete last record moved to {keep.name}")
    with path.open("r+b") as fh:
        fh.truncate(end)
        fh.seek(end)
        if not has_data_end:
            fh.write(bytes([_OP_DATA_END]) + (4).to_bytes(8, "little") + bytes(4))
        footer = bytes(8) + bytes(8) + bytes(4)  # no summary section, no summary CRC
        fh.write(bytes([_OP_FOOTER]) + len(footer).to_bytes(8, "little") + footer + _MCAP_MAGIC)
        fh.flush()
        os.fsync(fh.fileno())
    return f"{path.name}: ended at the kill; data end and footer appended" + (
        f" ({notes[0]})" if notes else "")


def _free_name(path: Path) -> Path:
    candidate, n = path, 0
    while candidate.exists():
        n += 1
        candidate = path.with_name(f"{path.name}{n}")
    return candidate


def _metadata(bag: Path, storage: str, files: list[Path]) -> tuple[dict[str, Any], int,
                                                                   dict[str, int], float]:
    """rosbag2 metadata (version 9, as rosbags writes it) of the recovered storage files."""
    store = tactile_typestore()
    topics: dict[tuple[str, str], dict[str, Any]] = {}
    start, end, total = 2**63 - 1, 0, 0
    per_file = []
    for path in files:
        try:
            with Reader(path) as reader:
                count = reader.message_count
                first, last = (reader.start_time, reader.end_time - 1) if count else (0, 0)
                if count:
                    start, end = min(start, first), max(end, last)
                total += count
                per_file.append({"path": path.name,
                                 "starting_time": {"nanoseconds_since_epoch": first},
                                 "duration": {"nanoseconds": last - first},
                                 "message_count": count})
                for c in reader.connections:
                    ext = c.ext
                    assert isinstance(ext, ConnectionExtRosbag2)
                    digest = c.digest
                    if not digest and c.msgtype in store.fielddefs:
                        digest = store.hash_rihs01(c.msgtype)
                    entry = topics.setdefault((c.topic, c.msgtype), {
                        "topic_metadata": {
                            "name": c.topic,
                            "type": c.msgtype,
                            "serialization_format": ext.serialization_format,
                            "offered_qos_profiles": dump_qos_v9(ext.offered_qos_profiles),
                            "type_description_hash": digest,
                        },
                        "message_count": 0,
                    })
                    entry["message_count"] += c.msgcount
        except ReaderError as exc:
            raise BagError(f"cannot read {path} after recovery: {exc}") from exc
    if not topics:
        raise BagError(f"{bag}: the storage holds no topics (the recorder was killed before "
                       "it registered them); nothing to reindex")
    if not total:
        start = end = 0
    duration = max(0, end - start)
    info = {
        "version": 9,
        "storage_identifier": storage,
        "relative_file_paths": [p.name for p in files],
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": total,
        "topics_with_message_count": list(topics.values()),
        "compression_format": "",
        "compression_mode": "",
        "files": per_file,
        "custom_data": None,
        "ros_distro": "rosbags",
    }
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in topics.values()}
    return {"rosbag2_bagfile_information": info}, total, counts, duration / 1e9


def _readable(bag: Path) -> str | None:
    """None if the bag opens with its metadata.yaml, else why not."""
    try:
        with Reader(bag) as reader:
            _ = reader.connections
    except (ReaderError, OSError, KeyError, ValueError) as exc:
        return str(exc)
    return None


def reindex_bag(path: str | Path, storage: str | None = None, force: bool = False) -> Reindexed:
    """Finish a killed recorder's storage file(s) and write the bag's metadata.yaml."""
    bag = Path(path)
    if not bag.exists():
        raise BagError(f"bag {bag} does not exist")
    if not bag.is_dir():
        raise BagError(f"{bag} is not a bag directory")
    if storage is not None and storage not in STORAGES:
        raise BagError(f"storage must be one of {STORAGES}, got {storage!r}")
    meta = bag / "metadata.yaml"
    if (meta.exists() or meta.is_symlink()) and not force:
        problem = _readable(bag)
        if problem is None:
            raise BagError(f"bag {bag} already has a valid metadata.yaml; nothing to repair "
                           "(--force rebuilds it and keeps the old one as metadata.yaml.bak)")
        raise BagError(f"bag {bag} has a metadata.yaml that cannot be used ({problem}); "
                       "rerun with --force to rebuild it (the old one is kept as "
                       "metadata.yaml.bak)")
    found = storage_files(bag)
    if storage is None:
        if len(found) > 1:
            raise BagError(f"bag {bag} holds both .db3 and .mcap files; say which with "
                           "--storage sqlite3 or --storage mcap")
        if not found:
            raise BagError(f"{bag} holds no .db3 or .mcap file: not a rosbag2 bag")
        storage = next(iter(found))
    files = found.get(storage, [])
    if not files:
        raise BagError(f"bag {bag} holds no {STORAGE_SUFFIXES[storage]} file")
    recover = _recover_sqlite if storage == "sqlite3" else _finish_mcap
    notes = tuple(recover(f) for f in files)
    metadata, total, counts, duration_s = _metadata(bag, storage, files)
    stream = StringIO()
    yaml = YAML(typ="safe")
    yaml.default_flow_style = False
    yaml.dump(metadata, stream)
    backup = None
    if meta.exists() or meta.is_symlink():
        backup = _free_name(bag / "metadata.yaml.bak")
        shutil.copy2(meta, backup, follow_symlinks=False)
    atomic_write(meta, stream.getvalue().encode())
    return Reindexed(bag, storage, total, counts, duration_s, notes, backup)


def main(argv: Sequence[str] | None = None) -> None:
    """Console script ``bag_reindex``: one line on success, one line and exit 1 on error."""
    parser = argparse.ArgumentParser(
        prog="bag_reindex",
        description="Rebuild a bag's metadata.yaml from its storage file, as `ros2 bag "
                    "reindex` does: for the bag of a killed bag_recorder (which writes "
                    "metadata.yaml only when it closes the bag). sqlite3: SQLite's crash "
                    "recovery keeps every committed flush (the recorder's flush_period_s, "
                    "0.5 s by default) and drops the transaction open at the kill. MCAP: the "
                    "incomplete last record is moved to <file>.torn-tail and a footer is "
                    "appended. Nothing is deleted.",
        epilog="Example: bag_reindex run.bag && bag_replay run.bag")
    parser.add_argument("bag", help="bag directory (holding a .db3 or .mcap file)")
    parser.add_argument("--storage", "-s", choices=STORAGES,
                        help="storage of the bag (default: the one whose file it holds)")
    parser.add_argument("--force", action="store_true",
                        help="rebuild even if metadata.yaml exists (the old one is kept as "
                             "metadata.yaml.bak)")
    args = parser.parse_args(argv)
    try:
        done = reindex_bag(args.bag, args.storage, args.force)
    except BagError as exc:
        print(f"bag_reindex: {exc}", file=sys.stderr)
        raise SystemExit(1) from None
    except OSError as exc:
        print(f"bag_reindex: {args.bag}: {exc.strerror or exc}"
              f"{f' ({exc.filename})' if exc.filename else ''}", file=sys.stderr)
        raise SystemExit(1) from None
    topics = ", ".join(f"{t} {n}" for t, n in done.topic_counts.items())
    kept = f"; previous metadata kept as {done.backup.name}" if done.backup else ""
    print(f"bag_reindex: {done.bag}: wrote metadata.yaml ({done.storage}, "
          f"{done.message_count} messages over {done.duration_s:.1f} s: {topics}); "
          f"{'; '.join(done.notes)}{kept}")

"""A killed recording keeps what was flushed; bag_reindex repairs it and destroys nothing."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest
from rosbags.rosbag2 import Reader
from tactile_bags.bags import (
    GRAPH_TOPICS,
    BagError,
    BagRecorder,
    ClockPacer,
    read_bag,
)
from tactile_bags.repair import main as reindex_main
from tactile_bags.repair import reindex_bag

TOPICS = {t: GRAPH_TOPICS[t] for t in ("/rh/tactile", "/exploration/trial")}
T0 = 1_700_000_000 * 10**9

# A recorder process that writes `flushed` messages, then either flushes (a long period) or
# waits out its short period (so the next write flushes), writes `pending` more and is then
# killed (SIGKILL: no handler, no close, no metadata.yaml).
_CHILD = """
import os, signal, sys, time
from tactile_bags.bags import BagRecorder, GRAPH_TOPICS
path, storage, flushed, pending, period = sys.argv[1:6]
topics = {t: GRAPH_TOPICS[t] for t in ("/rh/tactile", "/exploration/trial")}
rec = BagRecorder(path, topics, storage, flush_period_s=float(period))
def write(i):
    topic = "/exploration/trial" if i % 10 == 0 else "/rh/tactile"
    rec.write(topic, T0 + i * 10**7, b"m%d" % i)
for i in range(int(flushed)):
    write(i)
if float(period) > 1:
    rec.flush()
else:
    time.sleep(2 * float(period))
for i in range(int(flushed), int(flushed) + int(pending)):
    write(i)
os.kill(os.getpid(), signal.SIGKILL)
""".replace("T0", str(T0))


def _killed_bag(tmp_path: Path, storage: str, flushed: int, pending: int,
                period: float = 60.0) -> Path:
    bag = tmp_path / f"{storage}.bag"
    proc = subprocess.run(
        [sys.executable, "-c", _CHILD, str(bag), storage, str(flushed), str(pending),
         str(period)], capture_output=True, timeout=60)
    assert proc.returncode == -signal.SIGKILL, proc.stderr.decode()
    assert not (bag / "metadata.yaml").exists()
    return bag


def _listing(path: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(path.iterdir()) if p.is_file()}


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_killed_recording_keeps_every_flushed_message_after_reindex(tmp_path, storage):
    bag = _killed_bag(tmp_path, storage, flushed=120, pending=15)
    with pytest.raises(BagError, match="bag_reindex"):
        list(read_bag(bag))
    done = reindex_bag(bag)
    messages = list(read_bag(bag))
    assert [m.data for m in messages] == [b"m%d" % i for i in range(120)]
    assert [m.stamp_ns for m in messages] == [T0 + i * 10**7 for i in range(120)]
    assert done.message_count == 120
    assert done.topic_counts == {"/rh/tactile": 108, "/exploration/trial": 12}
    with Reader(bag) as reader:  # the metadata is what a cleanly closed bag would say
        assert reader.message_count == 120
        assert reader.start_time == T0 and reader.end_time == T0 + 119 * 10**7 + 1
        assert {c.topic: c.msgcount for c in reader.connections} == done.topic_counts
        assert all(c.digest.startswith("RIHS01_") for c in reader.connections)


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_a_write_after_the_flush_period_flushes_on_its_own(tmp_path, storage):
    bag = _killed_bag(tmp_path, storage, flushed=30, pending=1, period=0.1)
    reindex_bag(bag)
    assert len(list(read_bag(bag))) >= 30


def test_an_mcap_cut_inside_a_record_keeps_the_torn_bytes_aside(tmp_path):
    bag = _killed_bag(tmp_path, "mcap", flushed=40, pending=0)
    mcap = bag / "mcap.bag.mcap"
    whole = mcap.read_bytes()
    torn = whole[len(whole) // 2:len(whole) // 2 + 50]  # like a chunk write cut by the kill
    mcap.write_bytes(whole + torn[:1] + (10**6).to_bytes(8, "little") + torn)
    done = reindex_bag(bag)
    assert "torn-tail" in done.notes[0]
    kept = bag / "mcap.bag.mcap.torn-tail"
    assert kept.read_bytes() == torn[:1] + (10**6).to_bytes(8, "little") + torn
    assert mcap.read_bytes().startswith(whole)
    assert len(list(read_bag(bag))) == 40


def test_reindex_keeps_a_valid_metadata_file_and_backs_it_up_with_force(tmp_path):
    bag = _killed_bag(tmp_path, "sqlite3", flushed=20, pending=0)
    reindex_bag(bag)
    before = _listing(bag)
    with pytest.raises(BagError, match=r"already has a valid metadata\.yaml"):
        reindex_bag(bag)
    assert _listing(bag) == before
    (bag / "metadata.yaml").write_text("not: [a bag")
    with pytest.raises(BagError, match="--force"):
        reindex_bag(bag)
    done = reindex_bag(bag, force=True)
    assert done.backup == bag / "metadata.yaml.bak"
    assert done.backup.read_text() == "not: [a bag"
    assert len(list(read_bag(bag))) == 20


def test_reindex_refuses_what_is_not_a_killed_bag_and_changes_nothing(tmp_path):
    with pytest.raises(BagError, match="does not exist"):
        reindex_bag(tmp_path / "absent")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(BagError, match=r"no \.db3 or \.mcap"):
        reindex_bag(empty)
    junk = tmp_path / "junk"
    junk.mkdir()
    (junk / "junk.db3").write_bytes(b"hello, not a database")
    with pytest.raises(BagError, match="not an SQLite database"):
        reindex_bag(junk)
    (junk / "junk.mcap").write_bytes(b"")
    with pytest.raises(BagError, match="--storage"):
        reindex_bag(junk)
    with pytest.raises(BagError, match="not an MCAP file"):
        reindex_bag(junk, storage="mcap")
    fifo = tmp_path / "fifo"
    fifo.mkdir()
    os.mkfifo(fifo / "fifo.mcap")
    with pytest.raises(BagError, match="not a regular file"):
        reindex_bag(fifo)
    assert _listing(junk) == {"junk.db3": b"hello, not a database", "junk.mcap": b""}
    assert not (fifo / "metadata.yaml").exists() and not (empty / "metadata.yaml").exists()


def test_bag_reindex_command_answers_in_one_line(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        reindex_main([str(tmp_path / "absent")])
    assert exit_.value.code == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("bag_reindex: ") and "does not exist" in err
    bag = _killed_bag(tmp_path, "mcap", flushed=5, pending=0)
    reindex_main([str(bag)])
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and "wrote metadata.yaml" in out and "5 messages" in out
    with pytest.raises(SystemExit) as help_:
        reindex_main(["--help"])
    assert help_.value.code == 0
    text = capsys.readouterr().out
    assert "metadata.yaml" in text and "--force" in text and "--storage" in text


def test_a_closed_bag_is_one_sqlite_file_and_readers_name_leftover_logs(tmp_path):
    bag = tmp_path / "clean.bag"
    with BagRecorder(bag, TOPICS) as rec:
        for i in range(10):
            rec.write("/rh/tactile", T0 + i, b"x")
    assert sorted(p.name for p in bag.iterdir()) == ["clean.bag.db3", "metadata.yaml"]
    with sqlite3.connect(bag / "clean.bag.db3") as con:
        assert con.execute("PRAGMA journal_mode").fetchone()[0] == "delete"
    assert len(list(read_bag(bag))) == 10
    (bag / "clean.bag.db3-wal").write_bytes(b"\0" * 32)
    with pytest.raises(BagError, match=r"not closed cleanly.*bag_reindex --force"):
        list(read_bag(bag))


def test_readers_refuse_missing_and_foreign_paths_with_what_to_do(tmp_path):
    with pytest.raises(BagError, match="does not exist"):
        list(read_bag(tmp_path / "absent"))
    (tmp_path / "dir").mkdir()
    with pytest.raises(BagError, match="not a rosbag2 bag"):
        list(read_bag(tmp_path / "dir"))
    (tmp_path / "file.txt").write_text("x")
    with pytest.raises(BagError, match="not a rosbag2 bag"):
        list(read_bag(tmp_path / "file.txt"))


def test_clock_pacer_bounds_the_rate_and_never_goes_back():
    sent: list[int] = []
    pacer = ClockPacer(sent.append, hz=40.0)
    for k in range(1000):  # 1 kHz of offers over one second of wall time
        pacer.offer(k / 1000, T0 + k * 10**6 - (5 * 10**6 if k % 7 == 0 else 0))
    assert 40 <= len(sent) <= 41
    assert sent == sorted(sent)
    pacer.publish(T0)  # an older time is never published: the last one is repeated
    assert sent[-1] == sent[-2]
    with pytest.raises(BagError, match="/clock rate"):
        ClockPacer(sent.append, hz=0.0)

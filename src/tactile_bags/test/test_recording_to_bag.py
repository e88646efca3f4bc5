"""recording_to_bag: recordings (real CSV samples, npz trials, made-up CSVs) read back from
the bag with their recorded timing, finger slot and trial events; bad input refused."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from tactile_bags.bags import bag_topics, read_bag
from tactile_common.layout import COLUMNS, FINGERS
from tactile_common.messages import biotac_all_from_cdr
from tactile_common.recordings import (
    CSV_HEADER,
    NpzRecording,
    default_dataset_path,
    read_csv_recording,
)
from tactile_common.typestore import EXPLORATION_TRIAL, tactile_typestore

from tactile_bags import recording_to_bag as rtb

MSG_DIR = Path(__file__).resolve().parents[2] / "tactile_interfaces" / "msg"
GAP_NS = round(rtb.DEFAULT_GAP_S * 1e9)


@pytest.fixture(scope="module")
def store():
    if not MSG_DIR.is_dir():
        pytest.skip(f"tactile_interfaces msg directory {MSG_DIR} not found")
    return tactile_typestore(MSG_DIR)


DATASET = default_dataset_path()
needs_dataset = pytest.mark.skipif(
    DATASET is None, reason="real dataset biotac_slide_20_50 not found (set BIOTAC_SLIDE_20_50)")


def read_back(store, bag: Path):
    """(frames [(stamp, log, (5, 44))], events [(log, message)], clock log times)."""
    frames, events, clock = [], [], []
    for m in read_bag(bag):
        if m.topic == rtb.TACTILE_TOPIC:
            decoded = biotac_all_from_cdr(m.data)
            assert decoded is not None
            frames.append((decoded[0], m.stamp_ns, decoded[1]))
        elif m.topic == rtb.TRIAL_TOPIC:
            events.append((m.stamp_ns, store.deserialize_cdr(m.data, EXPLORATION_TRIAL)))
        else:
            clock.append(m.stamp_ns)
    return frames, events, clock


def stamp_of(msg) -> int:
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def check_layout(store, bag, recorded, finger, labels):
    """The bag holds each recorded trial (stamps_ns, (n, 44) frames) in order, re-based
    trial after trial with the default gap, in `finger`'s slot, bracketed by its events."""
    frames, events, _ = read_back(store, bag)
    assert len(frames) == sum(len(s) for s, _ in recorded)
    assert len(events) == 2 * len(recorded)
    slot = FINGERS.index(finger)
    at = 0
    previous_last = None
    for k, (stamps, values) in enumerate(recorded):
        part = frames[at: at + len(stamps)]
        at += len(stamps)
        got = np.array([s for s, _, _ in part])
        assert [log for _, log, _ in part] == got.tolist()  # log time = header stamp
        np.testing.assert_array_equal(got - got[0], stamps - stamps[0])
        if previous_last is not None:
            assert got[0] == previous_last + GAP_NS
        previous_last = int(got[-1])
        hand = np.stack([f for _, _, f in part])
        np.testing.assert_array_equal(hand[:, slot], values)
        assert not np.delete(hand, slot, axis=1).any()  # the other fingers rest at 0
        (start_log, start), (end_log, end) = events[2 * k], events[2 * k + 1]
        assert (start.phase, end.phase) == (0, 1)
        assert start_log < got[0] and end_log > got[-1]
        assert (stamp_of(start), stamp_of(end)) == (got[0], got[-1])
        for event in (start, end):
            assert event.object_name == labels[k]
            assert list(event.sliding_fingers) == [finger]
            assert list(event.holding_fingers) == []
    return frames, events


@needs_dataset
def test_two_real_csv_samples(store, tmp_path):
    csv_samples = sorted((DATASET.parent / "csv_samples").glob("mat*_bio.csv"))
    assert len(csv_samples) == 2, f"expected the two CSV samples beside {DATASET}"
    bag = tmp_path / "csv.bag"
    assert rtb.main([*map(str, csv_samples), "-o", str(bag), "--finger", "mf"]) == 0
    recs = [read_csv_recording(p) for p in csv_samples]
    assert [r.label for r in recs] == ["mat1", "mat20"]
    frames, events = check_layout(
        store, bag, [(r.stamps_ns, r.values) for r in recs], "mf", ["mat1", "mat20"])
    # the bag starts at the recording's own time: the first trial keeps its stamps exactly
    assert [s for s, _, _ in frames[: len(recs[0].stamps_ns)]] == recs[0].stamps_ns.tolist()
    assert [e.trial_id for _, e in events] == [0, 0, 1, 1]
    assert set(bag_topics(bag)) == {rtb.TACTILE_TOPIC, rtb.TRIAL_TOPIC}


@needs_dataset
def test_npz_trials_mcap_clock_no_labels_and_start(store, tmp_path):
    bag = tmp_path / "npz.bag"
    argv = [str(DATASET), "-o", str(bag), "--finger", "th", "--materials", "3,17",
            "--trials", "2-3", "--storage", "mcap", "--clock", "--no-labels", "--start", "100"]
    assert rtb.main(argv) == 0
    rec = NpzRecording.load(DATASET)
    chosen = np.flatnonzero(np.isin(rec.material, [3, 17]) & np.isin(rec.trial, [2, 3]))
    assert len(chosen) == 4
    recorded = [rec.trial_frames(int(i)) for i in chosen]
    frames, events = check_layout(store, bag, [(s, f) for f, s in recorded], "th", [""] * 4)
    assert frames[0][0] == 100 * 10**9
    assert [e.trial_id for _, e in events[::2]] == chosen.tolist()
    _, _, clock = read_back(store, bag)
    assert clock[0] == events[0][0] and clock[-1] == events[-1][0]
    assert set(np.diff(clock[:-1]).tolist()) == {rtb.CLOCK_PERIOD_NS}  # gaps included


def write_csv(path: Path, stamps: list[str], value: str = "7") -> Path:
    lines = [",".join(CSV_HEADER)] + [",".join([s] + [value] * len(COLUMNS)) + ","
                                      for s in stamps]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_made_up_csv_keeps_its_jittered_timing(store, tmp_path):
    stamps = ["12.000000000", "12.010000007", "12.019999990", "12.045000000"]
    src = write_csv(tmp_path / "cork_take3.csv", stamps)
    bag = tmp_path / "b"
    assert rtb.main([str(src), "-o", str(bag), "--finger", "lf", "--gap", "0.5"]) == 0
    frames, events, _ = read_back(store, bag)
    assert [s for s, _, _ in frames] == [12 * 10**9, 12_010_000_007, 12_019_999_990,
                                         12_045_000_000]
    assert events[0][1].object_name == "cork_take3"
    assert frames[0][2][FINGERS.index("lf")].tolist() == [7] * len(COLUMNS)


def refused(capsys, argv: list[str], message: str, out: Path) -> None:
    assert rtb.main(argv) == 1
    err = capsys.readouterr().err
    assert message in err, err
    assert not out.exists()
    assert not [p for p in out.parent.iterdir() if p.name.endswith(".partial")]


def test_bad_inputs_are_refused_naming_the_problem(capsys, tmp_path):
    good = write_csv(tmp_path / "good.csv", ["1.0", "1.01"])
    out = tmp_path / "out.bag"
    base = ["-o", str(out), "--finger", "ff"]
    refused(capsys, [str(tmp_path / "none.csv"), *base], "none.csv: no such file", out)
    (tmp_path / "hdr.csv").write_text("time,a,b\n1,2,3\n")
    refused(capsys, [str(tmp_path / "hdr.csv"), *base], "hdr.csv:1: unknown CSV layout", out)
    back = write_csv(tmp_path / "back.csv", ["1.0", "1.02", "1.01"])
    refused(capsys, [str(back), *base], "back.csv:4: timestamp is not after line 3's", out)
    same = write_csv(tmp_path / "same.csv", ["1.0", "1.0"])
    refused(capsys, [str(same), *base], "same.csv:3: timestamp is not after line 2's", out)
    half = write_csv(tmp_path / "half.csv", ["1.0"], value="2.5")
    refused(capsys, [str(half), *base], "half.csv:2: column tdc: 2.5 is not a whole", out)
    refused(capsys, [str(good), str(tmp_path / "d.npz"), *base], "give one .npz dataset", out)
    refused(capsys, [str(good), "--materials", "1", *base], "select trials of an npz", out)
    refused(capsys, [str(good), *base, "--gap", "0"], "gap between trials must be", out)
    assert rtb.main([str(good), "-o", str(good / "b"), "--finger", "ff"]) == 1
    assert f"{good} is not an existing directory" in capsys.readouterr().err


def test_an_unwritable_directory_is_one_line(capsys, monkeypatch, tmp_path):
    good = write_csv(tmp_path / "good.csv", ["1.0", "1.01"])

    def denied(**_kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(rtb.tempfile, "mkdtemp", denied)
    assert rtb.main([str(good), "-o", str(tmp_path / "b"), "--finger", "ff"]) == 1
    assert f"cannot write a bag in {tmp_path}: Permission denied" in capsys.readouterr().err


@pytest.mark.parametrize("kind", ["dir", "file", "symlink"])
def test_an_existing_output_is_never_touched(capsys, tmp_path, kind):
    good = write_csv(tmp_path / "good.csv", ["1.0", "1.01"])
    out = tmp_path / "out.bag"
    if kind == "dir":
        out.mkdir()
        (out / "mine.txt").write_text("user data")
    elif kind == "file":
        out.write_text("user data")
    else:
        out.symlink_to(tmp_path / "nowhere")
    assert rtb.main([str(good), "-o", str(out), "--finger", "ff"]) == 1
    assert "already exists" in capsys.readouterr().err
    if kind == "dir":
        assert [p.name for p in out.iterdir()] == ["mine.txt"]
    elif kind == "file":
        assert out.read_text() == "user data"
    else:
        assert out.is_symlink()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["good.csv", "out.bag"]


def fake_npz(path: Path, timestamp: np.ndarray | None = None) -> Path:
    """Materials 1 and 2, trials 1..3 each, 4 frames a trial."""
    n = 24
    stamps = 5.0 + 0.01 * np.arange(n) if timestamp is None else timestamp
    np.savez(path, frames=np.ones((n, 44), dtype=np.int16), timestamp=stamps,
             offsets=np.arange(0, n + 1, 4), material=np.repeat([1, 2], 3),
             trial=np.tile([1, 2, 3], 2), columns=np.array(COLUMNS),
             material_names=np.array(["Cork", "Felt"]))
    return path


def test_npz_selection_refusals(capsys, tmp_path):
    out = tmp_path / "out.bag"
    base = [str(fake_npz(tmp_path / "d.npz")), "-o", str(out), "--finger", "ff"]
    refused(capsys, [*base, "--materials", "2,5"], "no material 5 (materials are 1..2)", out)
    refused(capsys, [*base, "--trials", "4"], "no trial number 4 in the chosen", out)
    refused(capsys, [*base, "--trials", "x"], "--trials: 'x' is not a number", out)
    refused(capsys, [*base, "--materials", "5-3"], "--materials: '5-3' must be", out)
    refused(capsys, [*base, "--trials", "1-999999999"], "--trials: '1-999999999' must be", out)
    stamps = 5.0 + 0.01 * np.arange(24)
    stamps[13] = stamps[12]
    base[0] = str(fake_npz(tmp_path / "e.npz", stamps))
    refused(capsys, base, "trial 3 (material 2, trial 1): frame 1's timestamp is not after", out)
    assert rtb.main([*base, "--materials", "1"]) == 0  # the other trials are fine


def test_a_conversion_cut_short_leaves_nothing(monkeypatch, tmp_path):
    good = write_csv(tmp_path / "good.csv", [f"1.{i:02d}" for i in range(20)])
    calls = []

    def failing(*args):
        calls.append(args)
        if len(calls) > 5:
            raise KeyboardInterrupt
        return real(*args)

    real = rtb.biotac_all_to_cdr
    monkeypatch.setattr(rtb, "biotac_all_to_cdr", failing)
    with pytest.raises(KeyboardInterrupt):
        rtb.main([str(good), "-o", str(tmp_path / "out.bag"), "--finger", "ff"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["good.csv"]

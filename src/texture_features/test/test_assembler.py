"""TrialAssembler: dropped, duplicated, shuffled and late frames; memory bounds; events."""

import numpy as np
import pytest
from texture_features.assembler import AssemblerConfig, TrialAssembler
from texture_features.descriptors import compute_descriptor
from texture_features.errors import ConfigError, TrialEventError, WindowError
from texture_features.events import PHASE_END, PHASE_START, StampedTrialEvent

MS = 1_000_000


def random_frames(rng, n, start_ns=1_000_000_000, period_ns=10_000_000):
    """n frames of integer counts (5, 44) with stamps every period_ns."""
    stamps = start_ns + period_ns * np.arange(n, dtype=np.int64)
    return stamps, np.rint(rng.uniform(0, 300, size=(n, 5, 44)))


def start(tid, stamp, fingers=("ff", "mf"), label="cork"):
    return StampedTrialEvent(tid, PHASE_START, int(stamp), label, tuple(fingers))


def end(tid, stamp, label="", fingers=()):
    return StampedTrialEvent(tid, PHASE_END, int(stamp), label, tuple(fingers))


def test_in_order_stream_gives_direct_window():
    rng = np.random.default_rng(0)
    stamps, frames = random_frames(rng, 120)
    asm = TrialAssembler()
    out = []
    out += asm.add_event(start(3, stamps[10], fingers=("rf", "ff")))
    for s, f in zip(stamps, frames, strict=True):
        out += asm.add_frame(s, f)
        if s == stamps[89]:
            out += asm.add_event(end(3, stamps[89]))
    assert len(out) == 1
    t = out[0]
    assert (t.trial_id, t.label, t.fingers) == (3, "cork", ("ff", "rf"))
    direct = frames[10:90][:, [0, 2]]
    np.testing.assert_array_equal(t.window, direct)
    np.testing.assert_array_equal(t.stamps_ns, stamps[10:90])
    assert t.missing_fraction == 0.0
    np.testing.assert_allclose(
        compute_descriptor(t.window), compute_descriptor(direct), rtol=1e-9, atol=1e-9
    )


def test_dropped_shuffled_and_late_frames_equal_direct_window():
    rng = np.random.default_rng(1)
    stamps, frames = random_frames(rng, 400)
    first, last = 50, 349  # trial spans frames 50..349 (3 s)
    keep = np.sort(rng.choice(400, size=360, replace=False))
    order = keep.copy()
    # shuffle within blocks of 8 frames: out-of-order delivery
    for i in range(0, order.size, 8):
        rng.shuffle(order[i : i + 8])
    items = [("frame", int(i)) for i in order]
    # the start event arrives 5 frames late, the end event 3 frames early
    items.insert(int(np.searchsorted(keep, first)) + 5, ("start", first))
    items.insert(int(np.searchsorted(keep, last)) - 3, ("end", last))
    asm = TrialAssembler(AssemblerConfig(grace_s=0.1))
    out = []
    for kind, i in items:
        if kind == "frame":
            out += asm.add_frame(stamps[i], frames[i])
        elif kind == "start":
            out += asm.add_event(start(1, stamps[i], fingers=("th", "lf")))
        else:
            assert out == []
            out += asm.add_event(end(1, stamps[i], label="felt"))
    assert len(out) == 1
    t = out[0]
    inside = keep[(keep >= first) & (keep <= last)]
    direct = frames[inside][:, [3, 4]]
    assert t.fingers == ("lf", "th")
    assert t.label == "felt"
    np.testing.assert_array_equal(t.window, direct)
    expected = last - first + 1  # frames on the grid in [start, end]
    assert t.missing_fraction == pytest.approx(1 - inside.size / expected)
    assert t.missing_fraction > 0
    np.testing.assert_allclose(
        compute_descriptor(t.window), compute_descriptor(direct), rtol=1e-9, atol=1e-9
    )


@pytest.mark.parametrize("lost", [[], [0], [150], [299], [0, 1, 2, 150, 299]])
def test_every_lost_frame_is_counted(lost):
    """A window on the frame grid holds duration x rate + 1 frames: one loss must show."""
    rng = np.random.default_rng(5)
    stamps, frames = random_frames(rng, 300)
    jitter = rng.integers(-2 * MS, 2 * MS, size=300)  # 2 ms jitter is not a loss
    jitter[[0, -1]] = 0  # the events are stamped with the first and last frame
    asm = TrialAssembler()
    asm.add_event(start(0, stamps[0]))
    for i in range(300):
        if i not in lost:
            asm.add_frame(stamps[i] + jitter[i], frames[i])
    (t,) = asm.add_event(end(0, stamps[-1])) or asm.flush()
    assert t.n_frames == 300 - len(lost)
    assert t.missing_fraction == pytest.approx(len(lost) / 300)


def test_events_off_the_frame_grid_count_no_phantom_loss():
    rng = np.random.default_rng(6)
    stamps, frames = random_frames(rng, 100)
    for before, after in ((0.5, 0.85), (0.85, 0.5), (0.01, 0.3)):
        asm = TrialAssembler()
        asm.add_event(start(0, stamps[0] - before * 10 * MS))
        for s, f in zip(stamps, frames, strict=True):
            asm.add_frame(s, f)
        (t,) = asm.add_event(end(0, stamps[-1] + after * 10 * MS)) or asm.flush()
        assert t.missing_fraction == 0.0, (before, after)
    asm = TrialAssembler()  # 1.5 periods before the first frame: one frame was lost
    asm.add_event(start(0, stamps[0] - 15 * MS))
    for s, f in zip(stamps, frames, strict=True):
        asm.add_frame(s, f)
    (t,) = asm.add_event(end(0, stamps[-1])) or asm.flush()
    assert t.missing_fraction == pytest.approx(1 / 101)


def test_duplicates_ignored_and_counted():
    rng = np.random.default_rng(2)
    stamps, frames = random_frames(rng, 30)
    asm = TrialAssembler()
    asm.add_event(start(0, stamps[0]))
    for s, f in zip(stamps, frames, strict=True):
        asm.add_frame(s, f)
        asm.add_frame(s, f + 1)  # same stamp again: the first one wins
    (t,) = asm.add_event(end(0, stamps[-1]))
    assert asm.stats.duplicate_frames == 30
    np.testing.assert_array_equal(t.window, frames[:, :2])


def test_waits_for_grace_then_poll_and_flush():
    rng = np.random.default_rng(3)
    stamps, frames = random_frames(rng, 20)
    asm = TrialAssembler(AssemblerConfig(grace_s=0.05))
    asm.add_event(start(0, stamps[0]))
    for s, f in zip(stamps[:10], frames[:10], strict=True):
        asm.add_frame(s, f)
    assert asm.add_event(end(0, stamps[9])) == []
    assert asm.pending_trials == (0,)
    # a late frame stamped inside the trial is still accepted
    assert asm.poll(stamps[9] + 40 * MS) == []
    (t,) = asm.poll(stamps[9] + 50 * MS)
    assert t.n_frames == 10
    asm.add_event(start(1, stamps[10]))
    asm.add_frame(stamps[10], frames[10])
    asm.add_event(end(1, stamps[12]))
    (t1,) = asm.flush()
    assert t1.trial_id == 1
    assert t1.missing_fraction == pytest.approx(2 / 3)  # 1 of the 3 frames in [10, 12]


def test_end_before_last_frame_waits_for_it():
    rng = np.random.default_rng(4)
    stamps, frames = random_frames(rng, 10)
    asm = TrialAssembler()
    asm.add_event(start(0, stamps[0]))
    for s, f in zip(stamps[:8], frames[:8], strict=True):
        asm.add_frame(s, f)
    assert asm.add_event(end(0, stamps[9])) == []
    assert asm.add_frame(stamps[8], frames[8]) == []
    (t,) = asm.add_frame(stamps[9], frames[9])
    assert t.n_frames == 10


def test_memory_bounded_without_and_with_an_unended_trial():
    rng = np.random.default_rng(5)
    stamps, frames = random_frames(rng, 3000)
    asm = TrialAssembler(AssemblerConfig(retention_s=0.5, max_trial_s=5.0))
    for s, f in zip(stamps[:1000], frames[:1000], strict=True):
        asm.add_frame(s, f)
    assert asm.buffered_frames <= 51
    asm.add_event(start(0, stamps[1000]))
    for s, f in zip(stamps[1000:], frames[1000:], strict=True):
        asm.add_frame(s, f)
        assert asm.buffered_frames <= 5 * 100 + 60
    assert asm.stats.abandoned_trials == 1
    assert asm.open_trials == ()
    # a frame far older than anything needed is dropped, not buffered
    asm.add_frame(stamps[0], frames[0])
    assert asm.stats.late_frames_dropped == 1


def test_start_event_arriving_after_its_frames_within_retention():
    rng = np.random.default_rng(6)
    stamps, frames = random_frames(rng, 60)
    asm = TrialAssembler(AssemblerConfig(retention_s=1.0))
    for s, f in zip(stamps[:40], frames[:40], strict=True):
        asm.add_frame(s, f)
    asm.add_event(start(0, stamps[5], fingers=("mf",)))
    (t,) = asm.add_event(end(0, stamps[39]))
    np.testing.assert_array_equal(t.window, frames[5:40][:, [1]])


def test_event_bookkeeping():
    asm = TrialAssembler()
    assert asm.add_event(end(9, 10 * MS)) == []
    assert asm.stats.unmatched_ends == 1
    asm.add_event(start(1, 0))
    asm.add_event(start(1, 5 * MS, fingers=("th",)))
    assert asm.stats.restarted_trials == 1
    assert asm.flush() == []  # not ended yet
    assert asm.add_event(end(1, 20 * MS)) == []  # no frame seen yet: not past the end
    (t,) = asm.flush()
    assert (t.trial_id, t.n_frames, t.missing_fraction) == (1, 0, 1.0)
    assert t.window.shape == (0, 1, 44)
    asm.add_event(end(1, 30 * MS))
    assert asm.stats.unmatched_ends == 2


def test_empty_trial_descriptor_error_names_trial():
    asm = TrialAssembler(source="live")
    asm.add_event(start(4, 0))
    asm.add_event(end(4, 100 * MS))
    (t,) = asm.flush()
    with pytest.raises(WindowError, match="live: trial 4: empty window"):
        t.descriptor()


def test_assembled_window_is_checked_once_where_its_frames_enter(monkeypatch):
    # add_frame checks every frame; the trial's descriptor trusts the window it built
    import texture_features.descriptors as descriptors

    rng = np.random.default_rng(11)
    stamps, frames = random_frames(rng, 30)
    want = compute_descriptor(frames[:, :2])

    def checked_again(*_args, **_kwargs):
        raise AssertionError("the assembled window was checked a second time")

    monkeypatch.setattr(descriptors, "validate_window", checked_again)
    asm = TrialAssembler()
    asm.add_event(start(1, stamps[0]))
    for s, f in zip(stamps, frames, strict=True):
        asm.add_frame(s, f)
    (t,) = asm.add_event(end(1, stamps[-1]))
    np.testing.assert_array_equal(t.descriptor(), want)
    with pytest.raises(WindowError, match="NaN or infinite"):
        asm.add_frame(stamps[-1] + 10 * MS, np.full((5, 44), np.nan))


def test_two_trials_in_one_stream():
    rng = np.random.default_rng(7)
    stamps, frames = random_frames(rng, 100)
    asm = TrialAssembler()
    out = []
    for i, (s, f) in enumerate(zip(stamps, frames, strict=True)):
        if i == 10:
            out += asm.add_event(start(1, s, label="a"))
        if i == 60:
            out += asm.add_event(start(2, s, fingers=("th",), label="b"))
        out += asm.add_frame(s, f)
        if i == 40:
            out += asm.add_event(end(1, s))
        if i == 90:
            out += asm.add_event(end(2, s))
    assert [(t.trial_id, t.label, t.n_frames) for t in out] == [(1, "a", 31), (2, "b", 31)]


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: StampedTrialEvent(1, 2, 0, "", ("ff",)), "phase must be"),
        (lambda: StampedTrialEvent(1, PHASE_START, 0, "", ("toe",)), "unknown finger"),
        (lambda: StampedTrialEvent(1, PHASE_START, 0, "", ()), "at least one sliding finger"),
        (lambda: StampedTrialEvent(1, PHASE_START, -5, "", ("ff",)), "negative stamp"),
        (lambda: StampedTrialEvent(1, PHASE_START, 0, "", ("ff", "ff")), "twice"),
    ],
)
def test_bad_events_raise(make, message):
    with pytest.raises(TrialEventError, match=message):
        make()


def test_bad_frames_and_config_raise():
    asm = TrialAssembler()
    with pytest.raises(WindowError, match="expected shape"):
        asm.add_frame(0, np.zeros((4, 44)))
    with pytest.raises(WindowError, match="NaN"):
        asm.add_frame(0, np.full((5, 44), np.nan))
    with pytest.raises(ConfigError, match="grace_s"):
        AssemblerConfig(grace_s=-1.0)
    with pytest.raises(ConfigError, match="frame_rate_hz"):
        AssemblerConfig(frame_rate_hz=0.0)

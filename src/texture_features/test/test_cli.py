"""Command line: npz, CSV and bag inputs to a pickle-free table; errors and exit codes."""

import numpy as np
import pytest
from tactile_common.layout import COLUMNS
from texture_features.cli import main
from texture_features.csv_source import CSV_HEADER
from texture_features.descriptors import DEFAULT_CONFIG, DescriptorConfig, descriptor_names
from texture_features.errors import SourceFormatError
from texture_features.events import PHASE_END, PHASE_START, StampedTrialEvent
from texture_features.table import DescriptorTable

MS = 1_000_000


def fake_npz(tmp_path, n_trials=4, frames=30):
    rng = np.random.default_rng(0)
    n = n_trials * frames
    p = tmp_path / "real.npz"
    np.savez(
        p,
        frames=rng.integers(0, 200, size=(n, 44)).astype(np.int16),
        timestamp=1.5e9 + 0.01 * np.arange(n),
        offsets=np.arange(0, n + 1, frames),
        material=np.array([1, 2, 1, 2][:n_trials], dtype=np.int16),
        trial=np.array([1, 1, 2, 2][:n_trials], dtype=np.int16),
        columns=np.array(COLUMNS),
        material_names=np.array(["Cork", "Felt"]),
    )
    return p


def load_plain(path):
    with np.load(path, allow_pickle=False) as d:
        return {k: d[k] for k in d.files}


def test_npz_to_table(tmp_path, capsys):
    out = tmp_path / "t.npz"
    assert main(["npz", str(fake_npz(tmp_path)), "-o", str(out)]) == 0
    d = load_plain(out)
    assert d["values"].shape == (4, len(descriptor_names()))
    assert d["values"].dtype == np.float64
    assert d["names"].dtype.kind == "U"
    assert tuple(d["names"]) == descriptor_names()
    assert list(d["labels"]) == ["Cork", "Felt", "Cork", "Felt"]
    np.testing.assert_array_equal(d["trial_ids"], [0, 1, 2, 3])
    assert np.isfinite(d["values"]).all()
    assert "wrote 4 descriptor(s)" in capsys.readouterr().err
    table = DescriptorTable.load(out)
    np.testing.assert_array_equal(table.values, d["values"])


def test_blocks_limit_and_suffix(tmp_path):
    out = tmp_path / "t"
    args = ["npz", str(fake_npz(tmp_path)), "-o", str(out), "--blocks", "pac_bands", "--limit", "2"]
    assert main([*args, "--pac-bands", "5"]) == 0
    d = load_plain(tmp_path / "t.npz")
    assert d["values"].shape == (2, 5)
    cfg = DescriptorConfig(blocks=("pac_bands",), pac_bands=5)
    assert tuple(d["names"]) == descriptor_names(cfg)


def test_csv_samples_to_table(tmp_path, csv_samples):
    out = tmp_path / "c.npz"
    assert main(["csv", *map(str, csv_samples), "-o", str(out), "--finger", "mf"]) == 0
    d = load_plain(out)
    assert d["values"].shape == (2, len(descriptor_names(DEFAULT_CONFIG)))
    assert sorted(d["labels"]) == ["mat1", "mat20"]
    assert set(d["fingers"]) == {"mf"}


def test_bad_csv_exit_1_names_line(tmp_path, capsys):
    p = tmp_path / "bad.csv"
    p.write_text(",".join(CSV_HEADER) + "\n1,2,3\n")
    assert main(["csv", str(p), "-o", str(tmp_path / "o.npz")]) == 1
    err = capsys.readouterr().err
    assert "bad.csv:2: expected 45 values" in err
    assert not (tmp_path / "o.npz").exists()


def test_bag_to_table(tmp_path, write_bag, msg_dir):
    rng = np.random.default_rng(1)
    t0 = 10**18
    items = [(t0 + i * 10 * MS, t0 + i * 10 * MS, rng.integers(0, 99, (5, 44))) for i in range(60)]
    first = StampedTrialEvent(5, PHASE_START, t0 + 10 * MS, "cork", ("ff", "th"))
    items.insert(2, (t0 + 15 * MS, first))
    items.append((t0 + 600 * MS, StampedTrialEvent(5, PHASE_END, t0 + 500 * MS, "", ())))
    items.append((t0 + 601 * MS, StampedTrialEvent(6, PHASE_START, t0 + 700 * MS, "", ("mf",))))
    items.append((t0 + 602 * MS, StampedTrialEvent(6, PHASE_END, t0 + 800 * MS, "", ())))
    bag = write_bag(tmp_path / "bag", sorted(items, key=lambda it: it[0]))
    out = tmp_path / "b.npz"
    # trial 6 has no frames: an error naming it, unless skipped
    assert main(["bag", str(bag), "-o", str(out), "--msg-dir", str(msg_dir)]) == 1
    assert main(["bag", str(bag), "-o", str(out), "--msg-dir", str(msg_dir), "--skip-empty"]) == 0
    d = load_plain(out)
    assert list(d["trial_ids"]) == [5]
    assert list(d["fingers"]) == ["ff,th"]
    assert list(d["labels"]) == ["cork"]
    assert d["missing_fraction"][0] == pytest.approx(0.0)


def test_empty_bag_trial_message(tmp_path, write_bag, msg_dir, capsys):
    t0 = 10**18
    items = [
        (t0, StampedTrialEvent(6, PHASE_START, t0, "", ("mf",))),
        (t0 + 1, StampedTrialEvent(6, PHASE_END, t0 + 100 * MS, "", ())),
    ]
    bag = write_bag(tmp_path / "bag", items)
    assert main(["bag", str(bag), "-o", str(tmp_path / "o.npz"), "--msg-dir", str(msg_dir)]) == 1
    assert "trial 6: empty window" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "code", "message"),
    [
        (["npz"], 2, "required"),
        (["tar", "x", "-o", "y"], 2, "invalid choice"),
        (["npz", "x.npz", "-o", "y.npz", "--blocks", "bogus"], 2, "unknown descriptor block"),
        (["npz", "x.npz", "-o", "y.npz", "--limit", "0"], 2, "--limit"),
        (["npz", "absent.npz", "-o", "y.npz"], 1, "no such file"),
        (["bag", "absent_bag", "-o", "y.npz"], 1, "no such bag"),
        (["csv", "x.csv", "-o", "y.npz", "--finger", "toe"], 1, "unknown finger"),
    ],
)
def test_usage_and_data_errors(tmp_path, monkeypatch, capsys, argv, code, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "x.csv").write_text(",".join(CSV_HEADER) + "\n" + ",".join(["1"] * 45) + ",\n")
    assert main(argv) == code
    assert message in capsys.readouterr().err


def test_help_exits_zero(capsys):
    assert main(["--help"]) == 0
    assert "npz" in capsys.readouterr().out


def test_table_validation():
    with pytest.raises(SourceFormatError, match=r"shape \(1, 2\) but there are 1 names"):
        DescriptorTable(
            np.zeros((1, 2)),
            ("a",),
            ("b",),
            ("l",),
            np.zeros(1, np.int64),
            ("ff",),
            np.zeros(1),
            ("s",),
        )


def test_table_save_is_atomic(tmp_path, monkeypatch):
    """A save that fails at the rename leaves the previous table whole and no temp file."""
    import os

    def table(value):
        return DescriptorTable(
            np.full((1, 2), value), ("a", "b"), ("x", "x"), ("cork",), np.zeros(1, np.int64),
            ("ff",), np.zeros(1), ("s",))

    path = table(1.0).save(tmp_path / "t.npz")

    def fail(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError, match="disk full"):
        table(2.0).save(path)
    monkeypatch.undo()
    np.testing.assert_array_equal(DescriptorTable.load(path).values, [[1.0, 1.0]])
    assert [p.name for p in tmp_path.iterdir()] == ["t.npz"]
    mask = os.umask(0o022)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask  # what open() would give, not 0o600

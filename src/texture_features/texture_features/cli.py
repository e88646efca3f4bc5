"""Command line: turn the real dataset npz, CSV files or a bag into a descriptor table.

Examples::

    python -m texture_features.cli npz $DATASET/biotac_slide_20_50.npz -o real.npz
    python -m texture_features.cli csv mat1_1_bio.csv mat20_1_bio.csv -o two.npz
    python -m texture_features.cli bag recording/ -o sim.npz

Exit status: 0 on success, 1 for bad input data (message on stderr naming the
file and line or trial), 2 for bad command-line usage.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path

from texture_features.assembler import AssemblerConfig
from texture_features.bag_source import TACTILE_TOPIC, TRIAL_TOPIC, read_bag_trials
from texture_features.csv_source import read_csv_trial
from texture_features.dataset import RealDataset
from texture_features.descriptors import BLOCKS, DEFAULT_CONFIG, DescriptorConfig
from texture_features.table import DescriptorTable
from texture_features.trial import TrialWindow

EXIT_OK = 0
EXIT_DATA = 1
EXIT_USAGE = 2


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="extract_descriptors",
        description="Compute texture descriptors and save them as an npz table.",
    )
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-o", "--output", type=Path, required=True, help="output .npz table")
    common.add_argument(
        "--blocks",
        default=",".join(DEFAULT_CONFIG.blocks),
        help=f"comma-separated descriptor blocks (default: the default set); "
        f"known: {', '.join(BLOCKS)}",
    )
    common.add_argument(
        "--pac-bands", type=int, default=DEFAULT_CONFIG.pac_bands, help="number of PAC bands"
    )
    sub = parser.add_subparsers(dest="source", required=True)

    p_npz = sub.add_parser("npz", parents=[common], help="the real dataset npz")
    p_npz.add_argument("path", type=Path)
    p_npz.add_argument("--finger", default="ff", help="finger name recorded for its trials")
    p_npz.add_argument("--limit", type=int, default=None, help="only the first N trials")

    p_csv = sub.add_parser("csv", parents=[common], help="CSV files in the dataset layout")
    p_csv.add_argument("paths", type=Path, nargs="+")
    p_csv.add_argument("--finger", default="ff", help="finger name recorded for the trials")
    p_csv.add_argument("--label", default=None, help="label for every file (default: matX)")

    p_bag = sub.add_parser("bag", parents=[common], help="a rosbag2 bag (BiotacAll + trials)")
    p_bag.add_argument("path", type=Path)
    p_bag.add_argument("--msg-dir", type=Path, default=None, help="tactile_interfaces msg dir")
    p_bag.add_argument("--tactile-topic", default=TACTILE_TOPIC)
    p_bag.add_argument("--trial-topic", default=TRIAL_TOPIC)
    p_bag.add_argument(
        "--grace", type=float, default=0.01,
        help="seconds of stream past a trial's end to wait for its late frames (default 0.01, "
             "the feature node's grace_s: the descriptors the node computed live)",
    )
    p_bag.add_argument(
        "--skip-empty", action="store_true", help="skip trials without frames instead of failing"
    )
    return parser


def _trials(args: argparse.Namespace) -> Iterator[TrialWindow]:
    if args.source == "npz":
        dataset = RealDataset.load(args.path, finger=args.finger)
        n = dataset.n_trials if args.limit is None else min(args.limit, dataset.n_trials)
        for i in range(n):
            yield dataset.window(i)
    elif args.source == "csv":
        for path in args.paths:
            yield read_csv_trial(path, finger=args.finger, label=args.label)
    else:
        trials, stats = read_bag_trials(
            args.path,
            msg_dir=args.msg_dir,
            assembler_config=AssemblerConfig(grace_s=args.grace),
            tactile_topic=args.tactile_topic,
            trial_topic=args.trial_topic,
        )
        for trial in trials:
            if trial.n_frames == 0 and args.skip_empty:
                print(f"warning: {trial.context}: no frames, skipped", file=sys.stderr)
                continue
            yield trial
        if stats.late_frames_dropped or stats.duplicate_frames or stats.unmatched_ends:
            print(
                f"note: {stats.late_frames_dropped} late frame(s) dropped, "
                f"{stats.duplicate_frames} duplicate(s), {stats.unmatched_ends} unmatched end(s)",
                file=sys.stderr,
            )


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status instead of raising SystemExit."""
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code) if isinstance(exc.code, int) else EXIT_USAGE
    try:
        config = DescriptorConfig(
            blocks=tuple(b.strip() for b in args.blocks.split(",") if b.strip()),
            pac_bands=args.pac_bands,
        )
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if args.source == "npz" and args.limit is not None and args.limit < 1:
        print("error: --limit must be at least 1", file=sys.stderr)
        return EXIT_USAGE
    try:
        table = DescriptorTable.from_trials(_trials(args), config)
        if len(table) == 0:
            print("error: no trials to write", file=sys.stderr)
            return EXIT_DATA
        written = table.save(args.output)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_DATA
    except OSError as exc:
        print(f"error: cannot write {args.output}: {exc}", file=sys.stderr)
        return EXIT_DATA
    print(
        f"wrote {len(table)} descriptor(s) x {len(table.names)} values to {written}",
        file=sys.stderr,
    )
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())

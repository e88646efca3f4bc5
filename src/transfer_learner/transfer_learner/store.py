"""The model store: the whole learner state as one npz plus a JSON manifest, written atomically.

Layout of a model directory (see docs/model-format.md)::

    manifest.json              format name and version, member list, SHA-256 of the npz
    state-<version>-<id>.npz   every array (allow_pickle=False), incl. a JSON metadata member

The manifest is the commit point: the npz is written under a fresh name first
(temp file, fsync, rename), then the manifest (temp file, fsync, rename), then the
directory is fsynced and the state file the previous manifest named is removed. A crash
at any moment leaves either the old or the new model complete.

A save touches only files this store wrote: it refuses a non-empty directory that holds
no manifest of ours, and a store whose manifest or state file is damaged; in its own
store it replaces the manifest and removes only the state file the old manifest named
(plus one left by an interrupted save, recognised by the name the manifest reserved for
it). Loading reads only regular files, checks every size before reading (the npz members'
uncompressed sizes included), then the checksum, the member list with shapes and dtypes,
and the content, and builds a new learner; nothing is installed unless all of that
succeeds. File I/O and encoding are separate steps, so a caller can encode under its own
lock and write outside it; :class:`ModelDir` does that sequencing for a long-running host
(the node). What the npz holds is :mod:`transfer_learner.codec`'s business.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import io
import json
import math
import os
import re
import secrets
import stat
import threading
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray
from tactile_common.atomic_io import atomic_write
from tactile_common.safe_read import FileRefusedError, load_npz_bytes, read_regular_file

from transfer_learner import codec
from transfer_learner.errors import ModelFileError
from transfer_learner.state import LearnerState

FORMAT_NAME = "transfer_learner.model"
FORMAT_VERSION = codec.FORMAT_VERSION
READABLE_VERSIONS = (2, 3)
"""Format 2 loads its priors and no-transfer tasks as saved and its refit-mode hybrid tasks
by learning their samples again (:func:`~transfer_learner.codec.decode_format2_hybrid`)."""
MANIFEST = "manifest.json"
META_MEMBER = "meta.json"
MAX_MANIFEST_BYTES = 4 * 1024 * 1024
MAX_STATE_BYTES = 4 * 1024 * 1024 * 1024
NPY_HEADER_ALLOWANCE = 4096
"""Bytes allowed per npz member beyond its array data (the .npy header is 128 bytes or so)."""
_NPZ_NAME = re.compile(r"^state-\d+-[0-9a-f]{16}\.npz$")
_TOKEN = re.compile(r"^[0-9a-f]{16}$")
_TEMP_NAME = re.compile(r"^\.(manifest\.json|state-\d+-[0-9a-f]{16}\.npz)\.[a-z0-9_]{8}\.tmp$")
"""Temp files of :func:`atomic_write` for this store's own targets (``.<target>.<8>.tmp``)."""
_LISTED = 5


@dataclasses.dataclass(frozen=True)
class EncodedState:
    """A learner state serialised in memory: the npz bytes and the manifest fields describing it."""

    data: bytes
    model_version: int
    sha256: str
    members: dict[str, dict[str, Any]]


def encode_state(state: LearnerState) -> EncodedState:
    """Serialise a learner's whole state (CPU only, no file I/O: safe under a caller's lock)."""
    arrays, meta = codec.encode(state)
    for key, arr in arrays.items():
        if arr.dtype == object:
            raise ModelFileError(f"member {key} has dtype object, which the format does not allow")
    payload = dict(arrays)
    payload[META_MEMBER] = np.asarray(json.dumps(meta, sort_keys=True))
    buf = io.BytesIO()
    np.savez(buf, allow_pickle=False, **payload)
    data = buf.getvalue()
    return EncodedState(
        data=data, model_version=int(meta["model_version"]),
        sha256=hashlib.sha256(data).hexdigest(),
        members={k: {"shape": list(v.shape), "dtype": v.dtype.str}
                 for k, v in sorted(payload.items())})


def _listing(root: Path) -> list[str]:
    """Entry names of root, without this store's own temp files."""
    try:
        names = os.listdir(root)
    except OSError as exc:
        raise ModelFileError(f"cannot list {root}: {exc.strerror or exc}") from None
    return sorted(n for n in names if not _TEMP_NAME.match(n))


def _some(names: list[str]) -> str:
    shown = ", ".join(names[:_LISTED])
    return shown + (f", ... ({len(names)} in all)" if len(names) > _LISTED else "")


def inspect_store(directory: str | Path) -> dict[str, Any] | None:
    """The manifest of the store in directory, or None when it is empty or does not exist.

    Raises ModelFileError, naming the directory and the reason, when the directory is not
    a store of this learner (it holds other files and no manifest), or the store is
    damaged (unreadable manifest, or its state file missing or of the wrong size). Only
    the manifest is read and the state file's size looked at; :func:`read_state` checks
    the rest.
    """
    root = Path(directory)
    try:
        info = root.stat()
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise ModelFileError(f"cannot use {root}: {exc.strerror or exc}") from None
    if not stat.S_ISDIR(info.st_mode):
        raise ModelFileError(f"{root} is not a directory")
    names = _listing(root)
    if MANIFEST not in names:
        if not names:
            return None
        if any(_NPZ_NAME.match(n) for n in names):
            raise ModelFileError(
                f"{root} holds state files but no {MANIFEST} (the manifest was removed, or "
                f"the first save was interrupted): {_some(names)}")
        raise ModelFileError(f"{root} holds files this learner did not write: {_some(names)}")
    manifest = read_manifest(root)
    state = root / manifest["state_file"]
    try:
        st = state.stat()
    except OSError:
        raise ModelFileError(
            f"{root}: the state file {manifest['state_file']} its {MANIFEST} names is missing"
        ) from None
    if not stat.S_ISREG(st.st_mode) or st.st_size != manifest["state_bytes"]:
        raise ModelFileError(
            f"{root}: the state file {state.name} is not the {manifest['state_bytes']}-byte "
            f"file its {MANIFEST} names (truncated or replaced)")
    return manifest


def write_state(state: EncodedState, directory: str | Path) -> Path:
    """Write an encoded state into directory (created if needed); returns the manifest path.

    Refused, with nothing written, when the directory is not empty and not a store of this
    learner, or is a damaged store. In its own store the save replaces the manifest and
    then removes only the state file the old manifest named and a state file an
    interrupted save left under the name the old manifest reserved.
    """
    root = Path(directory)
    try:
        previous = inspect_store(root)
    except ModelFileError as exc:
        raise ModelFileError(
            f"save refused: {exc}; nothing was written, choose an empty or new directory"
        ) from None
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ModelFileError(f"cannot create model directory {root}: {exc}") from None
    reserved = previous.get("next_state_token") if previous else None
    if not isinstance(reserved, str) or not _TOKEN.match(reserved):
        reserved = None
    token = reserved or secrets.token_hex(8)
    name = f"state-{state.model_version}-{token}.npz"
    while (previous and name == previous["state_file"]) or (
            token != reserved and os.path.lexists(root / name)):
        token = secrets.token_hex(8)  # never write over a file this save did not reserve
        name = f"state-{state.model_version}-{token}.npz"
    next_token = secrets.token_hex(8)
    manifest = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "model_version": state.model_version,
        "state_file": name,
        "state_bytes": len(state.data),
        "sha256": state.sha256,
        "members": state.members,
        "next_state_token": next_token,
    }
    try:
        atomic_write(root / name, state.data)
        atomic_write(root / MANIFEST, json.dumps(manifest, indent=1, sort_keys=True).encode())
    except OSError as exc:
        raise ModelFileError(f"cannot write the model to {root}: {exc}") from None
    replaced = []
    if previous:  # committed: a failure from here on only leaves an orphan behind
        replaced.append(previous["state_file"])
        if reserved:
            pattern = re.compile(rf"^state-\d+-{reserved}\.npz$")
            with contextlib.suppress(ModelFileError):
                replaced += [n for n in _listing(root) if pattern.match(n)]
    for old in replaced:
        if old != name:
            with contextlib.suppress(OSError):
                (root / old).unlink()
    return root / MANIFEST


def save_state(state: LearnerState, directory: str | Path) -> Path:
    """Save a learner's whole state into directory (created if needed); returns the manifest."""
    return write_state(encode_state(state), directory)


class Snapshots(Protocol):
    """What :func:`save_learner` needs of a learner (the façade has it)."""

    def snapshot(self) -> LearnerState:
        """The learned state."""
        ...


def save_learner(learner: Snapshots, directory: str | Path) -> Path:
    """Save a :class:`~transfer_learner.learner.TransferLearner`'s state into directory."""
    return save_state(learner.snapshot(), directory)


def read_manifest(directory: str | Path) -> dict[str, Any]:
    """The validated manifest of a model directory."""
    path = Path(directory) / MANIFEST
    if not os.path.lexists(path):
        raise ModelFileError(f"no model in {directory}: {MANIFEST} not found")
    try:
        manifest = json.loads(read_regular_file(path, MAX_MANIFEST_BYTES))
    except FileRefusedError as exc:
        raise ModelFileError(f"{MANIFEST} refused: {exc}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ModelFileError(f"{path} is not a readable JSON manifest: {exc}") from None
    if not isinstance(manifest, dict):
        raise ModelFileError(f"{path} is not a JSON object")
    if manifest.get("format") != FORMAT_NAME:
        raise ModelFileError(
            f"{path} is not a {FORMAT_NAME} manifest (format {manifest.get('format')!r})"
        )
    version = manifest.get("format_version")
    if isinstance(version, bool) or version not in READABLE_VERSIONS:
        raise ModelFileError(
            f"{path}: model format version {version!r} is not supported "
            f"(this library reads {', '.join(map(str, READABLE_VERSIONS))})"
        )
    for key, kind in (("state_file", str), ("sha256", str), ("state_bytes", int),
                      ("members", dict), ("model_version", int)):
        if not isinstance(manifest.get(key), kind):
            raise ModelFileError(f"{path}: field {key!r} is missing or has the wrong type")
    if not _NPZ_NAME.match(manifest["state_file"]):
        raise ModelFileError(
            f"{path} names an invalid state file {manifest['state_file']!r}")
    return manifest


def _inflated_bound(members: dict[str, Any]) -> int:
    """Bytes the members the manifest lists inflate to at most (data plus header allowance)."""
    total = 0
    for key, spec in members.items():
        shape = spec.get("shape") if isinstance(spec, dict) else None
        if not isinstance(shape, list) or not all(
                isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in shape):
            raise ModelFileError(f"manifest member {key} has no valid shape: {spec}")
        try:
            itemsize = np.dtype(spec.get("dtype")).itemsize
        except (TypeError, ValueError):
            raise ModelFileError(f"manifest member {key} has no valid dtype: {spec}") from None
        total += math.prod(shape) * itemsize + NPY_HEADER_ALLOWANCE
        if total > MAX_STATE_BYTES:
            raise ModelFileError(
                f"manifest members add up to more than the {MAX_STATE_BYTES} bytes accepted")
    return total


def read_state(directory: str | Path) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
    """Arrays and metadata of a saved model, after every integrity check."""
    manifest = read_manifest(directory)
    path = Path(directory) / manifest["state_file"]
    expected = int(manifest["state_bytes"])
    if not 0 < expected <= MAX_STATE_BYTES:
        raise ModelFileError(f"manifest gives an implausible state size {expected}")
    bound = _inflated_bound(manifest["members"])
    try:
        data = read_regular_file(path, expected)
    except FileRefusedError as exc:
        raise ModelFileError(f"cannot read the model state: {exc}") from None
    if len(data) != expected:
        raise ModelFileError(
            f"{path.name} is {len(data)} bytes, the manifest says {expected} "
            "(truncated or replaced)"
        )
    if hashlib.sha256(data).hexdigest() != manifest["sha256"]:
        raise ModelFileError(f"{path.name} fails its SHA-256 check (corrupt or tampered)")
    try:
        arrays = load_npz_bytes(data, path.name, bound)
    except FileRefusedError as exc:
        raise ModelFileError(f"model state refused: {exc}") from None
    members = manifest["members"]
    missing = sorted(set(members) - set(arrays))
    extra = sorted(set(arrays) - set(members))
    if missing or extra:
        raise ModelFileError(
            f"state members disagree with the manifest: missing {missing}, unexpected {extra}"
        )
    for key, spec in members.items():
        arr = arrays[key]
        ok = isinstance(spec, dict) and list(arr.shape) == spec.get("shape")
        if not ok or arr.dtype.str != spec.get("dtype"):
            raise ModelFileError(
                f"member {key} is {arr.dtype.str}{list(arr.shape)}, the manifest says {spec}"
            )
    if META_MEMBER not in arrays:
        raise ModelFileError(f"state lacks its {META_MEMBER} member")
    try:
        meta = json.loads(str(arrays.pop(META_MEMBER)))
    except json.JSONDecodeError as exc:
        raise ModelFileError(f"state metadata is not valid JSON: {exc}") from None
    if not isinstance(meta, dict) or meta.get("model_version") != manifest["model_version"]:
        raise ModelFileError("state metadata disagrees with the manifest")
    return arrays, meta


def load_state(directory: str | Path) -> LearnerState:
    """The learner state saved in directory (raises ModelFileError, never half-loads)."""
    arrays, meta = read_state(directory)
    return codec.decode(arrays, meta)


def remove_stale_temp_files(directory: str | Path) -> list[str]:
    """Remove temp files an interrupted save left (only this store's own temp-name pattern)."""
    root = Path(directory)
    removed = []
    with contextlib.suppress(OSError):
        for name in sorted(os.listdir(root)):
            if _TEMP_NAME.match(name) and (root / name).is_file():
                with contextlib.suppress(OSError):
                    (root / name).unlink()
                    removed.append(name)
    return removed


def open_store(directory: str | Path) -> tuple[LearnerState | None, list[str]]:
    """Start-up: the state saved in directory (None when empty or absent), temp files removed.

    A directory that is not empty and not a readable store of this learner raises
    ModelFileError naming it, the reason and what to do; its files are not touched. Only
    after the store checked out (or is empty) are stale temp files removed; their names
    are returned.
    """
    root = Path(directory)
    try:
        manifest = inspect_store(root)
        learner = None if manifest is None else load_state(root)
    except ModelFileError as exc:
        raise ModelFileError(
            f"model_dir {root} is not a usable model store: {exc}; nothing in it was "
            "changed. Restore or repair its files, move them away, or set model_dir to an "
            "empty or new directory") from None
    return learner, remove_stale_temp_files(root) if root.is_dir() else []


Pending = tuple[int, EncodedState]
"""A serialised change waiting to be written: (its number in commit order, the bytes)."""


class ModelDir:
    """Keeps a model directory in step with a learner that concurrent requests change.

    A host calls :meth:`commit` under its own lock after each change (it numbers and
    serialises the state, no I/O) and :meth:`persist` after releasing it, before answering
    (it writes). One writer at a time; states are cumulative, so when a newer one is
    already on disk an older one is skipped, never written over it. :attr:`unsaved` says
    why the newest change is not on disk ("" when it is). With an empty directory nothing
    persists (memory only).
    """

    def __init__(self, directory: str) -> None:
        self.directory = directory
        self.unsaved = ""
        self._write_lock = threading.Lock()
        self._committed = 0  # states serialised (under the host's lock)
        self._written = 0  # newest of them on disk (under _write_lock)

    def commit(self, state: LearnerState) -> Pending | None:
        """Serialise a changed state (host lock held); None without a directory."""
        if not self.directory:
            return None
        self._committed += 1
        return self._committed, encode_state(state)

    def persist(self, pending: Pending | None) -> None:
        """Write a committed state (host lock not held); ModelFileError saying what was lost."""
        if pending is None:
            return
        seq, encoded = pending
        with self._write_lock:
            if seq <= self._written:
                return
            try:
                write_state(encoded, self.directory)
            except ModelFileError as exc:
                self.unsaved = (f"the change was made in memory but not saved to model_dir "
                                f"(the next change that saves writes it too): {exc}")
                raise ModelFileError(self.unsaved) from None
            self._written = seq
            self.unsaved = ""

    def snapshot(self, state: LearnerState) -> Pending:
        """Serialise the current state for :meth:`save_copy` (host lock held)."""
        return self._committed, encode_state(state)

    def save_copy(self, directory: str, snapshot: Pending) -> Path:
        """Save a snapshot into directory (host lock not held); returns the manifest path.

        Saving into the model directory itself counts as persisting: a state older than the
        one on disk is not written over it (the manifest on disk is returned instead).
        """
        seq, encoded = snapshot
        own = bool(self.directory) and _same_directory(directory, self.directory)
        with self._write_lock:
            if own and seq < self._written:
                return Path(self.directory) / MANIFEST
            path = write_state(encoded, directory)
            if own:
                self._written = seq
                if seq == self._committed:  # nothing newer waits to be saved
                    self.unsaved = ""
            return path


def _same_directory(a: str, b: str) -> bool:
    """Whether two paths name one directory (symlinks resolved; either may not exist yet)."""
    try:
        return Path(a).resolve() == Path(b).resolve()
    except (OSError, RuntimeError):
        return False

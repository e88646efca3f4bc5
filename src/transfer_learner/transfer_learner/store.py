"""The model store: the whole learner state as one npz plus a JSON manifest, written atomically.

Layout of a model directory (see docs/model-format.md)::

    manifest.json              format name and version, member list, SHA-256 of the npz
    state-<version>-<id>.npz   every array (allow_pickle=False), incl. a JSON metadata member

The manifest is the commit point: the npz is written under a fresh name first
(temp file, fsync, rename), then the manifest (temp file, fsync, rename), then the
directory is fsynced and older npz files are removed. A crash at any moment leaves
either the old or the new model complete. Loading checks the manifest, the
checksum, the member list with shapes and dtypes, and the content, and builds a new
learner; nothing is installed unless all of that succeeds.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import re
import secrets
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray
from texture_features.atomic_io import atomic_write

from transfer_learner.errors import ModelFileError

if TYPE_CHECKING:
    from transfer_learner.learner import TransferLearner

FORMAT_NAME = "transfer_learner.model"
FORMAT_VERSION = 2
READABLE_VERSIONS = (1, 2)
"""Version 2 added the learned metric (``standardizer.projection``, config ``metric``) and the
refit schedule and λ-search stop options; a version-1 file loads with their old behaviour."""
MANIFEST = "manifest.json"
META_MEMBER = "meta.json"
MAX_MANIFEST_BYTES = 4 * 1024 * 1024
MAX_STATE_BYTES = 4 * 1024 * 1024 * 1024
_NPZ_NAME = re.compile(r"^state-\d+-[0-9a-f]{16}\.npz$")


def _encode_npz(arrays: dict[str, NDArray[Any]]) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, allow_pickle=False, **arrays)
    return buf.getvalue()


def save_learner(learner: TransferLearner, directory: str | Path) -> Path:
    """Save the learner's whole state into directory (created if needed); returns the manifest."""
    root = Path(directory)
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ModelFileError(f"cannot create model directory {root}: {exc}") from None
    if not root.is_dir():
        raise ModelFileError(f"{root} is not a directory")
    arrays, meta = learner.to_state()
    for key, arr in arrays.items():
        if arr.dtype == object:
            raise ModelFileError(f"member {key} has dtype object, which the format does not allow")
    payload = dict(arrays)
    payload[META_MEMBER] = np.asarray(json.dumps(meta, sort_keys=True))
    data = _encode_npz(payload)
    name = f"state-{int(meta['model_version'])}-{secrets.token_hex(8)}.npz"
    manifest = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "model_version": int(meta["model_version"]),
        "state_file": name,
        "state_bytes": len(data),
        "sha256": hashlib.sha256(data).hexdigest(),
        "members": {
            k: {"shape": list(v.shape), "dtype": v.dtype.str} for k, v in sorted(payload.items())
        },
    }
    try:
        atomic_write(root / name, data)
        atomic_write(root / MANIFEST, json.dumps(manifest, indent=1, sort_keys=True).encode())
    except OSError as exc:
        raise ModelFileError(f"cannot write the model to {root}: {exc}") from None
    for old in root.glob("state-*.npz"):
        if old.name != name:
            with contextlib.suppress(OSError):
                old.unlink()
    return root / MANIFEST


def read_manifest(directory: str | Path) -> dict[str, Any]:
    """The validated manifest of a model directory."""
    path = Path(directory) / MANIFEST
    try:
        size = path.stat().st_size
        if size > MAX_MANIFEST_BYTES:
            raise ModelFileError(f"{path} is {size} bytes, larger than any valid manifest")
        manifest = json.loads(path.read_bytes())
    except FileNotFoundError:
        raise ModelFileError(f"no model in {directory}: {MANIFEST} not found") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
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
            f"model format version {version!r} is not supported "
            f"(this library reads {', '.join(map(str, READABLE_VERSIONS))})"
        )
    for key, kind in (("state_file", str), ("sha256", str), ("state_bytes", int),
                      ("members", dict), ("model_version", int)):
        if not isinstance(manifest.get(key), kind):
            raise ModelFileError(f"manifest field {key!r} is missing or has the wrong type")
    if not _NPZ_NAME.match(manifest["state_file"]):
        raise ModelFileError(f"manifest names an invalid state file {manifest['state_file']!r}")
    return manifest


def read_state(directory: str | Path) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
    """Arrays and metadata of a saved model, after every integrity check."""
    manifest = read_manifest(directory)
    path = Path(directory) / manifest["state_file"]
    expected = int(manifest["state_bytes"])
    if not 0 < expected <= MAX_STATE_BYTES:
        raise ModelFileError(f"manifest gives an implausible state size {expected}")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ModelFileError(f"cannot read the model state {path}: {exc}") from None
    if len(data) != expected:
        raise ModelFileError(
            f"{path.name} is {len(data)} bytes, the manifest says {expected} "
            "(truncated or replaced)"
        )
    if hashlib.sha256(data).hexdigest() != manifest["sha256"]:
        raise ModelFileError(f"{path.name} fails its SHA-256 check (corrupt or tampered)")
    arrays: dict[str, NDArray[Any]] = {}
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            for key in npz.files:
                arrays[key] = npz[key]
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise ModelFileError(f"{path.name} is not a valid npz archive: {exc}") from None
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


def load_learner(directory: str | Path) -> TransferLearner:
    """A new learner rebuilt from a saved model (raises ModelFileError, never half-loads)."""
    from transfer_learner.learner import TransferLearner

    arrays, meta = read_state(directory)
    return TransferLearner.from_state(arrays, meta)

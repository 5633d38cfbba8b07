"""Checkpoints, written atomically (a killed run leaves the previous epoch's file, never a partial one).

A run folder holds `checkpoint.pt` (everything to resume after the last finished epoch: model,
optimiser, scheduler, curves so far, run identity) and, when the run is complete, `model.pt`
(the final model's weights and the run's metadata, what evaluation loads).

A checkpoint may come from anywhere (a shared run folder, a download), so it is never unpickled with
code execution: files are read with `torch.load(weights_only=True)`, which rebuilds only tensors and
plain containers and refuses any other object. The metadata (`meta`, `identity`, `curves`) is stored as
JSON text inside the file, so it is plain data by construction and readable without torch.

torch's zip archive stores a CRC-32 of every record, which `torch.load` does not check: a flipped bit in a
weight loaded silently and gave another MSE. `load` checks every record's CRC first (`zipfile.testzip`).
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import torch

from diffslam.atomic import atomic_path
from diffslam.errors import DataError, ParamsError

CHECKPOINT = "checkpoint.pt"
FINAL_MODEL = "model.pt"
JSON_KEYS = ("meta", "identity", "curves")
"""Top-level entries stored as JSON text (metadata); the others (state dicts) are stored as tensors."""
_JSON_INDEX = "__json_keys__"


def save(obj: dict, path: str | Path) -> Path:
    """torch.save `obj` to `path` atomically, its `JSON_KEYS` entries as JSON text.

    The archive is built in memory: torch names its zip records after the file it writes, and the atomic
    write's temporary file carries the process id, so saving to it directly gave other bytes every run.
    From memory the records are always named "archive", and the same state gives the same file."""
    payload = {k: json.dumps(v) if k in JSON_KEYS else v for k, v in obj.items()}
    payload[_JSON_INDEX] = [k for k in obj if k in JSON_KEYS]
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    with atomic_path(path) as tmp:
        tmp.write_bytes(buffer.getvalue())
    return Path(path)


def load(path: str | Path, device: torch.device | str | None = None) -> dict:
    """Load a checkpoint or final model saved by `save`, tensors onto `device` (None: where they were saved);
    `DataError` if missing, corrupt, or holding anything but tensors and plain data (never executed)."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such checkpoint")
    _check_archive(path)
    try:
        obj = torch.load(path, map_location=device, weights_only=True)
    except Exception as err:  # torch raises many types for a corrupt or refused file
        reason = (str(err).strip().splitlines() or [type(err).__name__])[0]
        raise DataError(f"{path}: not a readable checkpoint of diffslam (refused: {reason})") from None
    if not isinstance(obj, dict):
        raise DataError(f"{path}: not a checkpoint of diffslam (holds a {type(obj).__name__}, not a dict)")
    try:
        for key in obj.pop(_JSON_INDEX, []):
            obj[key] = json.loads(obj[key])
    except (KeyError, TypeError, json.JSONDecodeError) as err:
        raise DataError(f"{path}: malformed checkpoint metadata ({err!r})") from None
    return obj


def _check_archive(path: Path) -> None:
    """`DataError` when `path` is not a whole zip archive or a record's bytes do not match its stored CRC-32."""
    try:
        with zipfile.ZipFile(path) as archive:
            bad = archive.testzip()
    except (zipfile.BadZipFile, OSError, EOFError, ValueError, NotImplementedError) as err:
        raise DataError(f"{path}: not a readable checkpoint of diffslam (a damaged archive: {err})") from None
    if bad is not None:
        raise DataError(f"{path}: damaged checkpoint: record '{bad}' does not match its stored checksum (CRC-32); "
                        "the file changed after it was written")


def load_model_state(run_dir: str | Path, device: torch.device | str | None = None) -> tuple[dict, dict]:
    """(state_dict, meta) of a finished run's `model.pt`."""
    path = Path(run_dir) / FINAL_MODEL
    obj = load(path, device)
    if not isinstance(obj.get("state_dict"), dict) or not isinstance(obj.get("meta"), dict):
        raise DataError(f"{path}: not a final model (needs 'state_dict' and 'meta')")
    return obj["state_dict"], obj["meta"]


def require_meta(meta: dict, keys: tuple[str, ...], source: str | Path, what: str) -> dict:
    """`meta` when it holds every key of `keys` with a mapping at 'model' where asked; else a `DataError` naming
    `source` as not a run of `what` (e.g. a GndNet run given where an autoencoder run is expected)."""
    missing = [k for k in keys if k not in meta]
    if missing or ("model" in keys and not isinstance(meta["model"], dict)):
        kind = meta.get("model") if isinstance(meta.get("model"), str) else "another model"
        raise DataError(f"{source}: not a {what} run (a run of {kind}; its metadata lacks {missing or ['model']})")
    return meta


def load_weights(module: torch.nn.Module, state: dict, source: str | Path) -> None:
    """Load `state` into `module`, or a one-line `DataError` naming `source` when its tensors do not fit the
    module (a run saved by another version of the model, or with other model parameters) or when a floating
    tensor holds NaN or inf (a diverged run: its outputs would be NaN, and its metrics with them)."""
    for key, value in state.items():
        if isinstance(value, torch.Tensor) and value.is_floating_point() and not torch.isfinite(value).all():
            bad = int((~torch.isfinite(value)).sum())
            raise DataError(f"{source}: tensor '{key}' holds {bad} NaN or inf value(s) of {value.numel()} "
                            "(a diverged run): re-run the stage that trained it")
    try:
        module.load_state_dict(state)
    except RuntimeError as err:
        missing = sorted(set(module.state_dict()) ^ set(state))[:3]
        detail = f"keys {', '.join(missing)} differ" if missing else "tensor shapes differ"
        raise DataError(f"{source}: its weights do not fit this {type(module).__name__} ({detail}): "
                        "re-run the stage that trained it") from err


def _flatten(obj: object, prefix: str = "") -> dict[str, object]:
    if isinstance(obj, dict):
        out: dict[str, object] = {}
        for key, value in obj.items():
            out.update(_flatten(value, f"{prefix}{key}."))
        return out
    return {prefix[:-1]: obj}


def check_resume_identity(stored: dict, requested: dict, path: str | Path) -> None:
    """`ParamsError` naming every key whose value differs between a checkpoint's run identity (seed, use_slam,
    training params) and the one asked to resume: an optimiser state or schedule of other parameters would
    silently continue the old run under the new run's name. Compared as JSON, as the checkpoint stores it."""
    old, new = _flatten(stored), _flatten(json.loads(json.dumps(requested)))
    differing = sorted(k for k in old.keys() | new.keys() if old.get(k, "<absent>") != new.get(k, "<absent>"))
    if differing:
        changes = ", ".join(f"{k} {old.get(k, '<absent>')!r} (asked {new.get(k, '<absent>')!r})" for k in differing)
        raise ParamsError(f"{path}: cannot resume, the checkpoint was written with other parameters: {changes}; "
                          "resume with the same parameters or train without --resume")

"""Sweep checkpoints: every finished chunk of a sweep writing ``OUT`` is saved as
``OUT.partial/chunk_NNNNN.npz`` beside a ``manifest.json`` that identifies the sweep (grid,
case hash, method, ensemble, seed, chunk layout); a rerun of the same sweep loads the
finished chunks, and a manifest that does not match is refused with a `SweepError`. Every
file is written atomically (a temporary file renamed into place)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import jax
import numpy as np

from drilljax.errors import SweepError
from drilljax.io.files import make_folder, write_atomic
from drilljax.model.case import Case


def case_hash(case: Case) -> str:
    """SHA-256 of a case: its tree structure (static fields included) and leaf values."""
    leaves, tree = jax.tree.flatten(case)
    h = hashlib.sha256(str(tree).encode())
    for x in leaves:
        a = np.asarray(x)
        h.update(f"{a.dtype}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def checkpoint_chunk(folder: Path | None) -> int | None:
    """The chunk size recorded in an existing checkpoint, if any."""
    try:
        return int(json.loads((folder / "manifest.json").read_text())["chunk_size"])
    except (TypeError, OSError, ValueError, KeyError):
        return None


def open_checkpoint(folder: Path, manifest: dict) -> dict[int, dict]:
    """Create the checkpoint folder or check the one there; returns the finished chunks."""
    mpath = folder / "manifest.json"
    if folder.exists():
        try:
            old = json.loads(mpath.read_text())
        except (OSError, ValueError):
            raise SweepError(f"{folder}: not a readable sweep checkpoint (no valid manifest.json); "
                             f"delete it or choose another --out") from None
        if old != manifest:
            diff = sorted(k for k in set(old) | set(manifest) if old.get(k) != manifest.get(k))
            raise SweepError(f"{folder}: a checkpoint of a different sweep ({', '.join(diff)} "
                             f"{'differs' if len(diff) == 1 else 'differ'}); "
                             f"delete it to start again or choose another --out")
    else:
        make_folder(folder)
        write_atomic(mpath, lambda p: Path(p).write_text(json.dumps(manifest, indent=1)))
    done = {}
    for i in range(manifest["n_chunks"]):
        f = folder / f"chunk_{i:05d}.npz"
        if f.exists():
            try:
                with np.load(f) as z:
                    done[i] = {k: z[k] for k in z.files}
            except (OSError, ValueError):
                continue  # unreadable: computed again
    return done


def save_chunk(folder: Path, i: int, arrays: dict) -> None:
    """Save finished chunk `i` (a dict of NumPy arrays) in the checkpoint `folder`, atomically."""
    def write(tmp):
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)

    write_atomic(folder / f"chunk_{i:05d}.npz", write)

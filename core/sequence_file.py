"""Our own sequence file: a CWF sequence as a compressed ``.npz``, tied to its mesh.

Arrays: version, fingerprint (TriMesh.fingerprint of the base mesh), frames (k,) int64,
omega (k, e) float64, amp (k, n) float64, z (k, n) complex128 (unit z̃), plus any extra
arrays. Saved atomically after the checks of :mod:`core.io_bounds`.
"""
from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from .atomic import atomic_write
from .errors import CWFError, TopologyMismatchError
from .io_bounds import check_output_values

__all__ = ["save_sequence", "load_sequence"]

_NPZ_VERSION = 1


def save_sequence(path, fingerprint, frames, omega, amp, z, **extra):
    """Save a CWF sequence atomically.

    Parameters
    ----------
    fingerprint : str            TriMesh.fingerprint of the base mesh
    frames : (k,) int            frame numbers
    omega : (k, e) float64, amp : (k, n) float64, z : (k, n) complex128 (unit z̃)
    extra : further arrays saved as is
    """
    omega = np.atleast_2d(np.asarray(omega, dtype=np.float64))
    amp = np.atleast_2d(np.asarray(amp, dtype=np.float64))
    z = np.atleast_2d(np.asarray(z, dtype=np.complex128))
    frames = np.asarray(frames, dtype=np.int64).reshape(-1)
    k = frames.size
    if not (omega.shape[0] == amp.shape[0] == z.shape[0] == k):
        raise CWFError(f"{path}: frame counts differ: frames {k}, omega {omega.shape[0]}, "
                       f"amp {amp.shape[0]}, z {z.shape[0]}")
    for key, x in (("omega", omega), ("amp", amp), ("z", z)):
        check_output_values(x, f"{path} ({key})")
    with atomic_write(path, "wb") as fh:
        np.savez_compressed(fh, version=np.int64(_NPZ_VERSION), fingerprint=np.str_(fingerprint),
                            frames=frames, omega=omega, amp=amp, z=z, **extra)


def load_sequence(path, fingerprint=None):
    """Load a sequence saved by :func:`save_sequence`; check the mesh fingerprint if given.

    Returns a dict of arrays (``fingerprint`` as str)."""
    path = Path(path)
    if not path.is_file():
        raise CWFError(f"{path}: cannot read (not a regular file)")
    try:
        with np.load(path, allow_pickle=False) as npz:
            d = {k: npz[k] for k in npz.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as err:
        raise CWFError(f"{path}: not a readable .npz ({type(err).__name__})") from None
    for key in ("fingerprint", "frames", "omega", "amp", "z"):
        if key not in d:
            raise CWFError(f"{path}: missing array '{key}'")
    d["fingerprint"] = str(d["fingerprint"])
    if fingerprint is not None and d["fingerprint"] != fingerprint:
        raise TopologyMismatchError(f"{path}: made on a different mesh topology "
                                    f"(fingerprint {d['fingerprint'][:12]}…, "
                                    f"mesh has {fingerprint[:12]}…)")
    return d

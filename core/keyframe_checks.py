"""Checks of generated keyframes before they are stored, and zero keyframes.

A stored keyframe is read back under the ranges of the core readers (:mod:`core.io`):
|ω_e| ≤ ``MAX_OMEGA``, 0 ≤ a ≤ ``MAX_AMPLITUDE``, |Re z̃|, |Im z̃| ≤ ``MAX_AMPLITUDE``, all
finite (the add-on's ``storage.read_arrays`` applies the same). :func:`check_storable`
applies them to a generated keyframe so that nothing is stored that reading refuses; the
message names the frame and says what to change.

Zero keyframes: a frame where nothing compresses has a = 0 everywhere. It stays a keyframe
(the cloth at rest, the arm not yet bent); :func:`fill_zero_keyframes` gives it the ω and
z̃ of its nearest wrinkled keyframe (the earlier one on a tie), so wrinkles growing in from
it carry the wrinkled keyframe's phase.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .cwf import CWF
from .errors import CWFError
from .io import MAX_AMPLITUDE, MAX_COORDINATE, MAX_OMEGA

__all__ = ["check_storable", "check_positions", "is_zero", "fill_zero_keyframes"]


def _first_bad(x, limit, lo=None):
    with np.errstate(invalid="ignore"):
        bad = ~np.isfinite(x) | (np.abs(x) > limit)
        if lo is not None:
            bad |= x < lo
    idx = np.flatnonzero(bad)
    return (int(idx[0]), float(x[idx[0]])) if idx.size else None


def check_storable(cwf, frame, wavelength=None):
    """Raise CWFError unless ``cwf`` (omega (e,), amp (n,), z (n,)) is within the stored
    keyframe ranges; the message names ``frame`` and the cause in an artist's words."""
    where = f"keyframe at frame {frame}"
    hit = _first_bad(np.asarray(cwf.omega, np.float64), MAX_OMEGA)
    if hit is not None:
        lam = "" if wavelength is None else f" ({wavelength:.3g})"
        raise CWFError(f"{where}: the wave turns by {hit[1]:.3g} radians along edge {hit[0]} "
                       f"(at most {MAX_OMEGA:g} can be stored): the wavelength{lam} is far "
                       "shorter than the mesh's edges or the deformed positions are not "
                       "plausible; use a longer wavelength; nothing was stored")
    hit = _first_bad(np.asarray(cwf.amp, np.float64), MAX_AMPLITUDE, lo=0.0)
    if hit is not None:
        raise CWFError(f"{where}: amplitude {hit[1]:.3g} at vertex {hit[0]} is out of range "
                       f"(0 .. {MAX_AMPLITUDE:g}); lower the amplitude; nothing was stored")
    z = np.asarray(cwf.z, np.complex128)
    for part in (z.real, z.imag):
        hit = _first_bad(part, MAX_AMPLITUDE)
        if hit is not None:
            raise CWFError(f"{where}: phase value {hit[1]:.3g} at vertex {hit[0]} is not "
                           "finite or out of range; nothing was stored")


def check_positions(V, frame):
    """Raise CWFError naming ``frame`` if a deformed position (n, 3) is not finite or beyond
    ``MAX_COORDINATE`` (e.g. a shape key with an infinite coordinate)."""
    try:
        V = np.asarray(V, np.float64)
    except (TypeError, ValueError):
        return                            # not numbers: validate_positions says so
    if V.ndim != 2 or V.shape[1] != 3:
        return
    with np.errstate(invalid="ignore"):
        bad = np.flatnonzero(~np.all(np.isfinite(V) & (np.abs(V) <= MAX_COORDINATE), axis=1))
    if bad.size:
        raise CWFError(f"frame {frame}: the deformed base has an invalid position at vertex "
                       f"{bad[0]} ({', '.join(f'{x:.3g}' for x in V[bad[0]])}; at most "
                       f"{MAX_COORDINATE:g}): check its shape keys and modifiers; nothing "
                       "was stored")


def is_zero(keyframe):
    """True if the keyframe has no wrinkle (a = 0 everywhere)."""
    return not np.any(np.asarray(keyframe.cwf.amp))


def fill_zero_keyframes(keyframes, previous=None):
    """Zero keyframes with the ω and z̃ of their nearest wrinkled keyframe.

    Parameters
    ----------
    keyframes : list of core.cwf.Keyframe (dataclasses with ``frame`` and ``cwf``), by frame
    previous : CWF or Keyframe or None   a wrinkled seed before the first one (used when no
        generated keyframe has wrinkles)

    Returns
    -------
    list of the same length: each zero keyframe replaced (``dataclasses.replace``) by one
    with CWF(ω_near, 0, z̃_near); the others as they are. Nothing wrinkled anywhere: the
    zero keyframes keep their own ω and z̃.
    """
    frames = np.array([k.frame for k in keyframes], dtype=np.float64)
    wrinkled = np.array([not is_zero(k) for k in keyframes], dtype=bool)
    if wrinkled.all():
        return list(keyframes)
    src = None
    if previous is not None:
        src = previous.cwf if hasattr(previous, "cwf") else previous
        if not np.any(np.asarray(src.amp)):
            src = None
    out = []
    idx = np.flatnonzero(wrinkled)
    for i, k in enumerate(keyframes):
        if wrinkled[i]:
            out.append(k)
            continue
        if idx.size:
            j = idx[np.argmin(np.abs(frames[idx] - frames[i]) + 1e-9 * (frames[idx] > frames[i]))]
            near = keyframes[j].cwf
        elif src is not None:
            near = src
        else:
            out.append(k)
            continue
        c = CWF(np.array(near.omega, np.float64), np.zeros_like(k.cwf.amp),
                np.array(near.z, np.complex128))
        out.append(dataclasses.replace(k, cwf=c))
    return out


def require_increasing(frames):
    """(K,) int64 of strictly increasing integer frames, or CWFError."""
    fr = np.asarray(frames)
    if fr.ndim != 1 or fr.size == 0 or fr.dtype.kind not in "iu":
        raise CWFError(f"frames: expected a non-empty 1D array of integers, got shape "
                       f"{fr.shape} dtype {fr.dtype}")
    bad = np.flatnonzero(np.diff(fr) <= 0)
    if bad.size:
        raise CWFError(f"frames: expected strictly increasing frames, got {fr[bad[0]]} then "
                       f"{fr[bad[0] + 1]} (index {bad[0] + 1})")
    return fr.astype(np.int64)

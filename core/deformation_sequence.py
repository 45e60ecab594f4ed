"""Sequences of keyframes generated from a deformation: placement, seeding, checks.

:func:`keyframes_from_deformation` generates a keyframe at each given frame, each seeded
from the one before (:meth:`core.deformation_keyframer.DeformationKeyframer.keyframe`), then gives
the zero keyframes (nothing compressed) the ω and z̃ of their nearest wrinkled keyframe
(:func:`core.keyframe_checks.fill_zero_keyframes`) and checks every keyframe against the
stored ranges (:func:`core.keyframe_checks.check_storable`): a refusal names the frame.
:func:`adaptive_frames` picks the keyframe frames among densely sampled ones
(:mod:`core.keyframe_placement`).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from .cwf import CWF
from .deformation_keyframer import DeformationKeyframer
from .errors import Cancelled, CWFError
from .keyframe_checks import (check_positions, check_storable, fill_zero_keyframes,
                              require_increasing)
from .keyframe_placement import TOLERANCE, place_keyframes, strain_signature
from .mesh import validate_mesh
from .strain import rest_frames, validate_positions
from .temporal_filter import AMPLITUDE_RATE, rate_limit_amplitude

__all__ = ["keyframe_from_deformation", "keyframes_from_deformation", "adaptive_frames",
           "bound_report"]


def keyframe_from_deformation(V0, F, V, wavelength, *, previous=None, frame=0,
                              wavelength_scale=None, mask=None, amplitude_mode="length",
                              amplitude=None, **options):
    """One-off form of :meth:`DeformationKeyframer.keyframe` (``options``: smoothing,
    critical_strain, seed_weight, max_fold_height, curvature_fraction)."""
    return DeformationKeyframer(V0, F, **options).keyframe(
        V, wavelength, frame=frame, wavelength_scale=wavelength_scale, mask=mask,
        amplitude_mode=amplitude_mode, amplitude=amplitude, previous=previous)


def adaptive_frames(V0, F, frames, positions, max_gap, *, tolerance=TOLERANCE,
                    critical_strain=1e-3, max_fold_height=None, should_cancel=None):
    """Indices into ``frames`` of the keyframes to generate (see
    :func:`core.keyframe_placement.place_keyframes`).

    V0 (n, 3), F (m, 3): rest mesh; frames (K,) consecutive sampled frames; positions
    (K, n, 3); max_gap int >= 1 (the largest gap, in sampled frames). Returns (k,) int64."""
    V0, F = validate_mesh(V0, F)
    fr = require_increasing(frames)
    if len(positions) != fr.size:
        raise CWFError(f"positions: expected {fr.size} frames of positions, got {len(positions)}")
    rf = rest_frames(V0, F)
    sig = []
    for i, f in enumerate(fr):
        if should_cancel is not None and should_cancel():
            raise Cancelled("keyframes from deformation cancelled")
        check_positions(positions[i], int(f))
        V = validate_positions(positions[i], V0.shape[0], f"positions[{i}]")
        sig.append(strain_signature(V0, F, V, 1.0, frames=rf, critical_strain=critical_strain,
                                    max_fold_height=max_fold_height))
    return place_keyframes(sig, max_gap, tolerance)


def keyframes_from_deformation(V0, F, frames, positions, wavelength, *, wavelength_scale=None,
                               mask=None, amplitude_mode="length", amplitude=None,
                               previous=None, progress=None, should_cancel=None,
                               amplitude_rate=AMPLITUDE_RATE, **options):
    """Keyframes at the given frames, each seeded from the one before (the API of
    ``keyframes_from_deformation`` in the add-on), their amplitudes then limited in time
    (:func:`core.temporal_filter.rate_limit_amplitude`).

    Parameters
    ----------
    V0 : (n, 3) float, F : (m, 3) int   rest mesh
    frames : (K,) int   strictly increasing frame numbers
    positions : (K, n, 3) float or sequence of (n, 3)   deformed positions per frame
    wavelength, wavelength_scale, mask, amplitude_mode, amplitude : as
        :meth:`DeformationKeyframer.keyframe`
    previous : keyframe-like or None   seed of the first generated keyframe (e.g. the
        existing keyframe before ``frames[0]``)
    progress : callable(fraction, message) or None;  should_cancel : callable() -> bool
        (True raises :class:`core.errors.Cancelled`, nothing is returned)
    amplitude_rate : float >= 0   the largest change of a vertex's full field a·z̃ per
        frame, × the largest amplitude of the sequence (0: unlimited)
    options : smoothing, critical_strain, seed_weight, max_fold_height, curvature_fraction

    Returns
    -------
    list of DeformationKeyframe (core.cwf.Keyframe), ready for
    :func:`core.interpolation.interpolate_keyframes`; zero keyframes (a = 0) carry the ω
    and z̃ of their nearest wrinkled keyframe. CWFError naming the frame if a deformed
    position or a keyframe value is beyond the stored ranges (nothing is returned).
    """
    fr = require_increasing(frames)
    if len(positions) != fr.size:
        raise CWFError(f"positions: expected {fr.size} frames of positions, got {len(positions)}")
    if isinstance(amplitude_rate, bool) or not np.isfinite(amplitude_rate) \
            or amplitude_rate < 0:
        raise CWFError(f"amplitude_rate: expected a number >= 0 (0: unlimited), "
                       f"got {amplitude_rate!r}")
    maker = DeformationKeyframer(V0, F, **options)
    n = maker.mesh.n_vertices
    out = []
    for i, f in enumerate(fr):
        if should_cancel is not None and should_cancel():
            raise Cancelled("keyframes from deformation cancelled")
        check_positions(positions[i], int(f))
        V = validate_positions(positions[i], n, f"positions[{i}]")
        kf = maker.keyframe(V, wavelength, frame=int(f), wavelength_scale=wavelength_scale,
                            mask=mask, amplitude_mode=amplitude_mode, amplitude=amplitude,
                            previous=previous)
        check_storable(kf.cwf, int(f), wavelength)
        out.append(kf)
        previous = kf
        if progress is not None:
            progress((i + 1) / fr.size, f"keyframe from deformation at frame {int(f)}")
    return fill_zero_keyframes(_limit_rate(out, fr, amplitude_rate), None)


def _limit_rate(keyframes, frames, rate):
    """The keyframes with rate-limited amplitudes (ω, z̃, field and bound kept)."""
    if rate == 0 or len(keyframes) < 2:
        return keyframes
    amps = np.stack([np.asarray(k.amp, np.float64) for k in keyframes])
    z = np.stack([np.asarray(k.z, np.complex128) for k in keyframes])
    lim = rate_limit_amplitude(frames, amps, rate, z=z)
    return [k if np.array_equal(a, k.amp) else
            replace(k, cwf=CWF(k.cwf.omega, a, k.cwf.z)) for k, a in zip(keyframes, lim)]


def bound_report(keyframes):
    """[(frame, vertices limited by the amplitude bound)] of the keyframes where it took
    effect (empty if nowhere)."""
    out = []
    for k in keyframes:
        b = getattr(k, "bound", None)
        if b is not None and b.n_limited:
            out.append((int(k.frame), b.n_limited))
    return out


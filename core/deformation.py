"""Wrinkle keyframes generated from a deformation of the base mesh: the public API.

One keyframe from rest positions V0 and deformed positions V (same triangles F):
:class:`DeformationKeyframer` (:mod:`core.deformation_keyframer`, where the method is
described step by step). Sequences of keyframes, their placement and checks:
:func:`keyframes_from_deformation`, :func:`adaptive_frames`, :func:`bound_report`
(:mod:`core.deformation_sequence`), :func:`check_storable` (:mod:`core.keyframe_checks`),
:func:`check_deformation_budget` (:mod:`core.keyframe_placement`).
"""
from __future__ import annotations

from .deformation_keyframer import (AMPLITUDE_MODES, ANISOTROPY, CONFIDENCE, CRITICAL_STRAIN,
                                    MAX_FOLD_HEIGHT, SEED_WEIGHT, SMOOTHING, CompressionField,
                                    DeformationKeyframe, DeformationKeyframer)
from .deformation_sequence import (adaptive_frames, bound_report, keyframe_from_deformation,
                                   keyframes_from_deformation)
from .keyframe_checks import check_storable
from .keyframe_placement import check_deformation_budget

__all__ = ["DeformationKeyframer", "DeformationKeyframe", "CompressionField",
           "keyframe_from_deformation", "keyframes_from_deformation", "AMPLITUDE_MODES",
           "ANISOTROPY", "CRITICAL_STRAIN", "SEED_WEIGHT", "SMOOTHING", "CONFIDENCE",
           "MAX_FOLD_HEIGHT", "adaptive_frames", "bound_report", "check_storable",
           "check_deformation_budget"]

"""Authoring: sources, regions, keyframes, timeline markers, keyframe planners, keyframes
from the deformation of the base, reference import."""

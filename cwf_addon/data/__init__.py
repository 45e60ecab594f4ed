"""Wrinkle data on objects: property groups, keyframe storage, migration of old files,
wrinkle layers, profile settings, UI state."""

"""Render farms: the OpenJD job bundle, its tasks, the farm commands."""

"""Viewport: the live preview, the scrub store, the sources overlay, picking geometry."""

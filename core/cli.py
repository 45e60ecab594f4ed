"""Command line of the core: ``python -m core <command> …``.

Each command lives in its own ``cli_<name>.py`` with ``add_<name>_parser`` and
``run_<name>``; this module only dispatches. Exit codes: 0 success, 2 bad input
(one line ``error: …`` on stderr, nothing written), 130 cancelled (Ctrl-C).
"""
from __future__ import annotations

import argparse
import importlib
import sys

from .errors import CWFError

# (command, module) in help order; a module missing from this checkout is skipped.
_COMMANDS = (
    ("upsample", "cli_upsample"),
    ("stripes", "cli_edit"),
    ("edit", "cli_edit"),
    ("design", "cli_edit"),
    ("interpolate", "cli_interpolate"),
)


def build_parser():
    parser = argparse.ArgumentParser(
        prog="python -m core",
        description="Complex Wrinkle Fields: upsample, design, edit and interpolate "
                    "wrinkle keyframes on triangle meshes (no Blender needed).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, modname in _COMMANDS:
        try:
            mod = importlib.import_module(f".{modname}", __package__)
        except ModuleNotFoundError as err:
            if err.name != f"{__package__}.{modname}":
                raise
            continue
        add = getattr(mod, f"add_{name}_parser", None)
        run = getattr(mod, f"run_{name}", None)
        if add is None or run is None:
            continue
        p = add(sub)
        p.set_defaults(_run=run)
    return parser


def main(argv=None):
    """Parse ``argv`` and run the command; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except CWFError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("cancelled", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

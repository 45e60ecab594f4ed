"""Command line of the core: ``python -m core <command> …``.

One module per command, each with ``add_parser(subparsers)`` and ``run(args)``; the
table :data:`COMMANDS` lists them in help order. Handlers raise :class:`CWFError`; only
:func:`main` turns it into the exit code. Exit codes: 0 success, 2 bad input (one line
``error: …`` on stderr, nothing written), 130 cancelled (Ctrl-C). RuntimeWarnings are
silenced (results are checked before writing); other warnings are printed as one
``warning: …`` line each after a successful run only.
"""
from __future__ import annotations

import argparse
import sys
import warnings

import numpy as np

from ..errors import Cancelled, CWFError
from . import design, edit, interpolate, stripes, upsample

__all__ = ["main", "build_parser", "COMMANDS"]

COMMANDS = {
    "upsample": upsample,
    "stripes": stripes,
    "edit": edit,
    "design": design,
    "interpolate": interpolate,
}


class _Parser(argparse.ArgumentParser):
    """argparse with usage errors as the one ``error:`` line of every other error."""

    def error(self, message):
        print(f"error: {self.prog}: {message}", file=sys.stderr)
        sys.exit(2)


def build_parser():
    parser = _Parser(
        prog="python -m core",
        description="Complex Wrinkle Fields: upsample, design, edit and interpolate "
                    "wrinkle keyframes on triangle meshes (no Blender needed).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, module in COMMANDS.items():
        module.add_parser(sub).set_defaults(_run=module.run)
    return parser


def main(argv=None):
    """Parse ``argv`` and run the command; returns the exit code."""
    args = build_parser().parse_args(argv)
    with warnings.catch_warnings(record=True) as caught, np.errstate(all="ignore"):
        warnings.simplefilter("always")
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            rc = int(args._run(args) or 0)
        except CWFError as err:
            print(f"error: {_one_line(err)}", file=sys.stderr)
            return 2
        except MemoryError:
            print(f"error: {args.command}: out of memory; lower the sizes or --max-memory",
                  file=sys.stderr)
            return 2
        except OSError as err:
            print(f"error: {err.filename or args.command}: {err.strerror or err}",
                  file=sys.stderr)
            return 2
        except (Cancelled, KeyboardInterrupt):
            print("cancelled", file=sys.stderr)
            return 130
    for w in [*getattr(args, "deprecated", ()), *(w.message for w in caught)]:
        print(f"warning: {_one_line(w)}", file=sys.stderr)
    return rc


def _one_line(msg):
    return " ".join(str(msg).split())

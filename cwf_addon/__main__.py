"""``python -m cwf_addon …`` with the PyPI bpy module (see :mod:`cwf_addon.cli`)."""
import sys

from . import cli

if __name__ == "__main__":
    sys.exit(cli.main(sys.argv[1:], standalone=True))

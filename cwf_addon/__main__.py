"""``python -m cwf_addon …`` with the PyPI bpy module (see :mod:`cwf_addon.cli`)."""
import sys

from . import cli, ensure_registered, interrupts

if __name__ == "__main__":
    code = cli.main(sys.argv[1:], standalone=True, register=ensure_registered)
    if interrupts.HELD:
        interrupts.exit_now(code)
    sys.exit(code)

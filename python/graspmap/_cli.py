"""The ``graspmap`` command, as the package installs it: the Rust command line run in this
process (the same code as the binary ``cargo build`` makes)."""

import sys

from ._core import command_line


def main() -> None:
    """``graspmap ARGS…``: exits with the command's code (0 success, 1 failure, 2 usage)."""
    sys.exit(command_line(["graspmap", *sys.argv[1:]]))

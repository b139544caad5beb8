"""``python -m graspmap ARGS…``: the ``graspmap`` command."""

from ._cli import main

main()

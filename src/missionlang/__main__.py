"""``python -m missionlang``: the same as the ``missionlang`` command."""

from missionlang.cli.app import main

main()

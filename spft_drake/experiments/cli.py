"""``spft experiment ...`` and ``spft report``: their argument parsers and commands."""


def add_parsers(sub) -> None:
    """Add this package's commands to ``spft``'s subparsers (``sub``)."""

"""``spft fake-hardware``: its argument parser and command."""


def add_parsers(sub) -> None:
    """Add this package's commands to ``spft``'s subparsers (``sub``)."""

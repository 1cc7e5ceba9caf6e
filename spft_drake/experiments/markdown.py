"""Small helpers for the Markdown the experiments and the report write."""

import math


def table(header: list[str], rows: list[list]) -> str:
    """A GitHub-flavoured Markdown table (a ``|`` inside a cell is escaped)."""

    def cell(c) -> str:
        return str(c).replace("|", "\\|")

    lines = ["| " + " | ".join(cell(c) for c in header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def num(value, digits: int = 3) -> str:
    """A number to ``digits`` significant figures (n/a for None or NaN)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return f"{value:.{digits}g}"


def fixed(value, decimals: int = 2) -> str:
    """A number with a fixed number of decimals (n/a for None or NaN)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    text = f"{value:.{decimals}f}"
    # No "-0.00" for a value that rounds to zero.
    return text[1:] if text.startswith("-") and not text.strip("-0.") else text


def figure(path: str, caption: str) -> str:
    """A Markdown image with its caption."""
    return f"![{caption}]({path})\n\n*{caption}*"


def join_path(prefix: str, name: str) -> str:
    """``prefix/name`` for a figure, or ``name`` when the page sits in the figure's folder."""
    return f"{prefix.rstrip('/')}/{name}" if prefix else name

"""Errors that carry a message fit for a user: file, row, field, accepted range."""


class SpftInputError(ValueError):
    """Bad input from a file or an argument; the CLI prints it and exits 2.

    Args:
        message: What is wrong and what would be accepted.
        path: The file it came from, if any.
        row: The 1-based data row (header excluded), if any.
        field: The field or column, if any.
    """

    def __init__(self, message, *, path=None, row=None, field=None):
        self.path = None if path is None else str(path)
        self.row = row
        self.field = field
        self.detail = message
        where = []
        if self.path is not None:
            where.append(self.path)
        if row is not None:
            where.append(f"row {row}")
        if field is not None:
            where.append(f"field '{field}'")
        prefix = ": ".join(where)
        super().__init__(f"{prefix}: {message}" if prefix else message)

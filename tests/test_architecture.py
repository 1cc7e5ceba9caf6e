"""The package's shape: no function over 80 code lines.

Counted from the AST: the lines a function's statements span, less its
docstring, blank lines and comment lines (a nested function counts on its
own, and in its parent's span too).
"""

import ast
from pathlib import Path

import spft_drake

LIMIT = 80
PACKAGE = Path(spft_drake.__file__).parent


def code_lines(function: ast.FunctionDef, source: list[str]) -> int:
    """Lines the function's statements span, less its docstring, blank and comment-only lines."""
    lines = set()
    for node in ast.walk(function):
        if isinstance(node, ast.stmt | ast.expr | ast.arg | ast.keyword):
            lines.update(range(node.lineno, (node.end_lineno or node.lineno) + 1))
    body = function.body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        if isinstance(body[0].value.value, str):
            lines -= set(range(body[0].lineno, body[0].end_lineno + 1))
    return sum(1 for n in lines if source[n - 1].strip() and not source[n - 1].strip().startswith("#"))


def _visit(node, prefix: str, source: list[str], sizes: dict[str, int]) -> None:
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
            name = f"{prefix}.{child.name}"
            sizes[name] = code_lines(child, source)
            _visit(child, name, source, sizes)
        elif isinstance(child, ast.ClassDef):
            _visit(child, f"{prefix}.{child.name}", source, sizes)


def function_sizes() -> dict[str, int]:
    """Code lines of every function and method in the package, by dotted name below ``spft_drake``."""
    sizes: dict[str, int] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        module = ".".join(path.relative_to(PACKAGE).with_suffix("").parts)
        text = path.read_text()
        _visit(ast.parse(text), module, text.splitlines(), sizes)
    return sizes


def test_the_line_count_is_that_of_the_statements():
    source = '''
def f(x):
    """Doc.

    More doc.
    """
    # a comment
    y = (x +
         1)

    return y
'''
    tree = ast.parse(source)
    assert code_lines(tree.body[0], source.splitlines()) == 4  # def, two lines of y, return


def test_no_function_is_longer_than_the_limit():
    sizes = function_sizes()
    assert len(sizes) > 500  # the walk found the package's functions
    over = {name: n for name, n in sizes.items() if n > LIMIT}
    assert not over, f"functions over {LIMIT} code lines: {over} (split them)"

"""The package's shape: no function over 80 code lines (issue: the builder in parts, one runner).

Counted from the AST: the lines a function's statements span, less its
docstring, blank lines and comment lines. ``LONG`` lists the functions not
split yet, with their size; the test fails when one grows, when a new one
passes the limit, and when a listed one is split (so the list only shrinks).
"""

import ast
from pathlib import Path

import spft_drake

LIMIT = 80
PACKAGE = Path(spft_drake.__file__).parent

#: Functions over the limit still to be split, with their code lines now.
LONG = {
    "core.docking.docking_step": 107,
    "multibody.sdf_model.platform_sdf": 105,
    "core.platform_check._failures": 96,
    "core.platform_design.platform_yaml": 95,
    "core.gravity.identify_gravity": 94,
    "core.fault_monitor.FaultChecker.check": 85,
}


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


def test_no_function_grows_past_the_limit():
    sizes = function_sizes()
    over = {name: n for name, n in sizes.items() if n > LIMIT}
    new = {name: n for name, n in over.items() if name not in LONG}
    assert not new, f"functions over {LIMIT} code lines: {new} (split them)"
    grown = {name: (n, LONG[name]) for name, n in over.items() if n > LONG[name]}
    assert not grown, f"listed long functions grew (now, listed): {grown}"
    split = sorted(name for name in LONG if sizes.get(name, 0) <= LIMIT)
    assert not split, f"split below {LIMIT} lines or gone: remove from LONG: {split}"

"""The length of a function in lines of code, for the tests that keep functions short.

A function's length is its lines of code: blank lines, comment lines and its docstring do not
count. Over :data:`LIMIT` a function needs a reason, in a comment ``# long: ...`` on the line
above its ``def`` (such a function is not counted).
"""

from __future__ import annotations

import ast

LIMIT = 80


def code_lines(source: str) -> dict[str, int]:
    """Function -> its lines of code, named by its qualified name in the file (``f``,
    ``Class.method``, ``outer.inner``)."""
    tree = ast.parse(source)
    lines = source.splitlines()
    out: dict[str, int] = {}

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.ClassDef):
                visit(child, f"{prefix}{child.name}.")
            elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                name = f"{prefix}{child.name}"
                n = _count(child, lines)
                if n is not None:
                    out[name] = n
                visit(child, f"{name}.")
            else:
                visit(child, prefix)

    visit(tree, "")
    return out


def _count(node: ast.FunctionDef | ast.AsyncFunctionDef, lines: list[str]) -> int | None:
    doc: set[int] = set()
    first = node.body[0]
    if (isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
            and isinstance(first.value.value, str)):
        doc = set(range(first.lineno, (first.end_lineno or first.lineno) + 1))
    start = min([node.lineno] + [d.lineno for d in node.decorator_list])
    if start >= 2 and lines[start - 2].strip().startswith("# long:"):
        return None
    return sum(
        1 for k in range(start, (node.end_lineno or node.lineno) + 1)
        if k not in doc and lines[k - 1].strip() and not lines[k - 1].strip().startswith("#")
    )

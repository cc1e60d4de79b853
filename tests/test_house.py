"""The house stays livable: the package's structure rules, read from its own source.

No two modules of ``nhplan`` import each other (imports inside functions count too), no
function is longer than 80 lines of code (numba kernels excepted, where a split would cost the
hot loop), no module is longer than 600 lines, task kinds are compared as strings only where
the YAML is parsed, and each solver key is spelled at most twice in ``nhplan/config``.
"""

from __future__ import annotations

import ast
import io
import re
import tokenize
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "nhplan"
MODULES = sorted(PACKAGE.rglob("*.py"))
MAX_FUNCTION_LINES = 80
MAX_MODULE_LINES = 600


def _name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


NAMES = {_name(p): p for p in MODULES}


def _is_package(name: str) -> bool:
    return NAMES[name].name == "__init__.py"


def _imports(path: Path) -> set[str]:
    """The nhplan modules that ``path`` imports anywhere in its body (lazy imports too)."""
    me = _name(path)
    package = me if _is_package(me) else me.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            # ``from pkg import sub`` imports the submodule; ``from pkg import name`` the package
            subs = [f"{mod}.{a.name}" for a in node.names if f"{mod}.{a.name}" in NAMES]
            targets = subs if len(subs) == len(node.names) else [mod, *subs]
        else:
            continue
        for target in targets:
            while target and target not in NAMES:  # ``import nhplan.a.b`` of a name inside
                target = target.rpartition(".")[0]
            if target and target != me and not me.startswith(target + "."):
                found.add(target)  # a module importing its own package's face is no circle
    return found


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_import_graph_finds_a_circle_when_there_is_one():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_two_modules_import_each_other():
    graph = {_name(p): _imports(p) for p in MODULES}
    assert _cycles(graph) == []


def _code_lines(lines: list[str], node: ast.AST) -> int:
    skip: set[int] = set()
    for sub in ast.walk(node):
        body = getattr(sub, "body", None)
        if (
            isinstance(sub, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef)
            and body
            and isinstance(body[0], ast.Expr)
            and isinstance(body[0].value, ast.Constant)
            and isinstance(body[0].value.value, str)
        ):
            skip.update(range(body[0].lineno, body[0].end_lineno + 1))
    return sum(
        1
        for i in range(node.lineno, node.end_lineno + 1)
        if i not in skip and lines[i - 1].strip() and not lines[i - 1].strip().startswith("#")
    )


def _jitted(tree: ast.AST) -> set[str]:
    """Names of the functions a module hands to a numba ``jit`` wrapper (``f = _jit(_f)``)."""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and "jit" in ast.unparse(node.func) and node.args:
            if isinstance(node.args[0], ast.Name):
                names.add(node.args[0].id)
    return names


def test_no_function_over_80_lines_of_code():
    long = []
    for path in MODULES:
        text = path.read_text()
        tree = ast.parse(text)
        lines = text.splitlines()
        kernels = _jitted(tree)
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = _code_lines(lines, node)
                if n > MAX_FUNCTION_LINES and node.name not in kernels:
                    long.append(f"{path.relative_to(PACKAGE.parent)}:{node.name} {n}")
    assert long == []


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE.parent)))
def test_no_module_over_600_lines(path):
    lines = len(path.read_text().splitlines())
    assert lines <= MAX_MODULE_LINES, f"{path.name}: {lines} lines"


TASK_KINDS = {"plan", "immobilize"}


def test_task_kinds_are_compared_as_strings_only_in_the_parser():
    found = []
    for path in MODULES:
        if path.is_relative_to(PACKAGE / "config"):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Compare):
                for side in (node.left, *node.comparators):
                    if isinstance(side, ast.Constant) and side.value in TASK_KINDS:
                        found.append(f"{path.relative_to(PACKAGE.parent)}:{node.lineno}")
    assert found == []


@pytest.mark.parametrize(
    "key",
    ["max_iterations", "time_limit_s", "theta_end", "gamma", "tolerance", "damping", "duration"],
)
def test_each_solver_key_is_spelled_at_most_twice_in_config(key):
    """Counted in code: names and string literals, not comments or docstrings."""
    spelled = []
    for path in sorted((PACKAGE / "config").rglob("*.py")):
        for tok in tokenize.generate_tokens(io.StringIO(path.read_text()).readline):
            docstring = tok.type == tokenize.STRING and tok.string.lstrip("rR").startswith('"""')
            if (tok.type == tokenize.NAME and tok.string == key) or (
                tok.type == tokenize.STRING
                and not docstring
                and re.search(rf"(?<!seed\.)\b{key}\b", tok.string)  # not task.seed's own
            ):
                spelled.append(f"{path.name}:{tok.start[0]}")
    assert len(spelled) <= 2, spelled

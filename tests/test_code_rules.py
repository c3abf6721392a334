"""The code's own rules, read from the sources with ``ast``: short signatures, no import cycle,
function-local imports only with their reason, and files that do one thing."""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("solver", "jobs", "service", "wcsph")
MAX_PARAMETERS = 12
MAX_LINES = 400


def _sources(folders):
    for folder in folders:
        yield from sorted((ROOT / folder).rglob("*.py"))


def _module_name(path):
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


MODULES = {_module_name(path): path for path in _sources(PACKAGES)}


def _own_module(name):
    """The project module an imported name lives in (its longest known prefix), or None."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def _imported(node, module, path):
    """The project modules one import statement names."""
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
    else:
        base = node.module or ""
        if node.level:
            package = module if path.name == "__init__.py" else module.rpartition(".")[0]
            for _ in range(node.level - 1):
                package = package.rpartition(".")[0]
            base = f"{package}.{base}" if base else package
        names = [f"{base}.{alias.name}" for alias in node.names] or [base]
        names.append(base)
    found = {_own_module(name) for name in names} - {None, module}
    return found


def _imports(module, path):
    """[(imported module, line, inside a function)] of one module."""
    tree = ast.parse(path.read_text())
    out = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                for target in sorted(_imported(child, module, path)):
                    out.append((target, child.lineno, in_function))
            nested = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            visit(child, nested)

    visit(tree, False)
    return out


IMPORTS = {module: _imports(module, path) for module, path in MODULES.items()}


def _cycles():
    """The strongly connected components of more than one module (Tarjan), every import counted."""
    graph = {m: {target for target, _, _ in edges} for m, edges in IMPORTS.items()}
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def connect(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in graph:
        if v not in index:
            connect(v)
    return found


def test_no_import_cycle_among_the_packages_modules():
    assert _cycles() == []


def test_a_function_local_import_of_the_project_says_why():
    """A project module imported inside a function (to keep a heavy package such as matplotlib,
    numba or mpi4py out of a process that does not need it) carries a comment on its line or the
    line above; every other import is at the top of its module."""
    silent = []
    for module, edges in IMPORTS.items():
        lines = MODULES[module].read_text().splitlines()
        for target, line, in_function in edges:
            if in_function and "#" not in lines[line - 1] and not lines[line - 2].strip().startswith("#"):
                silent.append(f"{MODULES[module].relative_to(ROOT)}:{line} imports {target}")
    assert silent == []


def _functions(folders):
    for path in _sources(folders):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                yield path, node


def _parameter_count(args):
    return (len(args.posonlyargs) + len(args.args) + len(args.kwonlyargs)
            + (args.vararg is not None) + (args.kwarg is not None))


def test_no_function_takes_more_than_twelve_parameters():
    """Numerics take records (options, constants, rows), not lists of arrays."""
    long = [f"{path.relative_to(ROOT)}:{node.lineno} {getattr(node, 'name', 'lambda')} "
            f"({_parameter_count(node.args)})"
            for path, node in _functions((*PACKAGES, "tests"))
            if _parameter_count(node.args) > MAX_PARAMETERS]
    assert long == []


@pytest.mark.parametrize("folder", (*PACKAGES, "tests"))
def test_no_source_file_is_over_400_lines(folder):
    """Past ~400 lines a file is doing two things."""
    long = [f"{path.relative_to(ROOT)} ({n})" for path in _sources((folder,))
            if (n := len(path.read_text().splitlines())) > MAX_LINES]
    assert long == []


def test_the_rules_see_what_they_check():
    """The readers are not blind: they find the modules, the imports and the functions."""
    assert {"solver.contract.config", "jobs.queue", "service.app", "wcsph"} <= set(MODULES)
    assert any(target == "solver.contract.errors" for target, _, _ in IMPORTS["solver.contract.config"])
    assert _parameter_count(ast.parse("def f(a, b=1, *c, d, **e): pass").body[0].args) == 5

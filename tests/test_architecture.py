"""The shape of the package (issue 22): no import cycle among ftctrl's modules (static imports,
function-level ones included), no module over 500 lines and no function over 80 (nested functions
and methods counted on their own). No exceptions: a new offender fails here."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "ftctrl"
MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 80


def _modules() -> dict[str, Path]:
    out = {}
    for p in PKG.rglob("*.py"):
        parts = list(p.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def _target(mod: str, is_pkg: bool, level: int, name: str | None) -> str | None:
    if not level:
        return name
    base = mod.split(".") if is_pkg else mod.split(".")[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join(base + ([name] if name else []))


def import_graph() -> dict[str, set[str]]:
    """Module -> the ftctrl modules it imports (``import x``, ``from x import y`` where y may be
    a submodule, relative or absolute, at any depth of the file: function-level imports count)."""
    mods = _modules()
    graph = {}
    for mod, path in mods.items():
        is_pkg = path.name == "__init__.py"
        deps = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                deps |= {a.name for a in node.names if a.name.startswith("ftctrl")}
            elif isinstance(node, ast.ImportFrom):
                target = _target(mod, is_pkg, node.level, node.module)
                if target and target.startswith("ftctrl"):
                    for a in node.names:
                        sub = f"{target}.{a.name}"
                        deps.add(sub if sub in mods else target)
        graph[mod] = {d for d in deps if d in mods and d != mod}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[frozenset[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, on, stack, out, counter = {}, {}, set(), [], [], [0]
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = set()
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.add(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(frozenset(comp))
    return out


def test_the_cycle_finder_finds_a_cycle_through_a_function_level_import():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": set()}
    assert cycles(g) == [frozenset({"a", "b", "c"})]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_the_graph_sees_relative_and_function_level_imports():
    g = import_graph()
    assert "ftctrl.plants.mujoco.plant" in g["ftctrl.plants.mujoco.entry"]  # imported inside build()
    assert "ftctrl.controllers.registry" in g["ftctrl.controllers.anftsmc"]  # from .registry import register


def test_no_import_cycle():
    found = cycles(import_graph())
    assert not found, sorted(sorted(c) for c in found)


def _sizes(pkg: Path = PKG, root: Path = ROOT) -> tuple[dict[str, int], dict[str, int]]:
    """Lines per module (``path``) and per function (``path:name``, the longest of that name in
    the module) of every ``*.py`` below ``pkg``."""
    modules, functions = {}, {}
    for p in sorted(pkg.rglob("*.py")):
        rel = p.relative_to(root).as_posix()
        text = p.read_text()
        modules[rel] = len(text.splitlines())
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                key = f"{rel}:{node.name}"
                functions[key] = max(functions.get(key, 0), node.end_lineno - node.lineno + 1)
    return modules, functions


def _offenders(pkg: Path = PKG, root: Path = ROOT) -> tuple[dict[str, int], dict[str, int]]:
    modules, functions = _sizes(pkg, root)
    return ({m: n for m, n in modules.items() if n > MAX_MODULE_LINES},
            {f: n for f, n in functions.items() if n > MAX_FUNCTION_LINES})


def test_the_size_check_finds_a_long_module_and_a_long_function(tmp_path):
    """At the limits nothing offends; one line more (a module of 501 lines, a method of 81) does."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_FUNCTION_LINES - 2))
    (pkg / "ok.py").write_text("def f():\n" + body + "\n    return 0\n" + "\n" * (MAX_MODULE_LINES - MAX_FUNCTION_LINES))
    assert _sizes(pkg, tmp_path) == ({"pkg/ok.py": MAX_MODULE_LINES}, {"pkg/ok.py:f": MAX_FUNCTION_LINES})
    assert _offenders(pkg, tmp_path) == ({}, {})
    (pkg / "sub" / "big.py").write_text("class C:\n    def g(self):\n" + "        y = 1\n" * (MAX_FUNCTION_LINES - 1)
                                        + "        return y\n" + "# -\n" * (MAX_MODULE_LINES - MAX_FUNCTION_LINES - 1))
    assert _offenders(pkg, tmp_path) == ({"pkg/sub/big.py": MAX_MODULE_LINES + 1},
                                         {"pkg/sub/big.py:g": MAX_FUNCTION_LINES + 1})


def test_no_module_over_500_lines_or_function_over_80():
    big, long = _offenders()
    assert not big, f"modules over {MAX_MODULE_LINES} lines: {big}"
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines: {long}"


def _code_words(path: Path) -> set[str]:
    """Names, attributes and string constants of a module's code (docstrings and comments left out)."""
    tree = ast.parse(path.read_text())
    docs = {id(n.body[0].value) for n in ast.walk(tree)
            if isinstance(n, (ast.Module, ast.ClassDef, ast.FunctionDef)) and n.body and isinstance(n.body[0], ast.Expr)
            and isinstance(n.body[0].value, ast.Constant)}
    out = set()
    for n in ast.walk(tree):
        if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docs:
            out.add(n.value)
        elif isinstance(n, ast.Name):
            out.add(n.id)
        elif isinstance(n, ast.Attribute):
            out.add(n.attr)
        elif isinstance(n, (ast.Import, ast.ImportFrom)):
            out |= {a.name for a in n.names} | {getattr(n, "module", None) or ""}
    return out


def test_the_generic_modules_do_not_name_a_plant():
    """The loop's helpers get a plant's concerns from its registry entry (ftctrl.plants.PlantEntry),
    never by its name."""
    for rel in ("ftctrl/limits.py", "ftctrl/progress.py", "ftctrl/runner.py", "ftctrl/sweep/runs.py",
                "ftctrl/sweep/spec.py"):
        words = [w for w in _code_words(ROOT / rel) if "mujoco" in w.lower()]
        assert not words, (rel, words)

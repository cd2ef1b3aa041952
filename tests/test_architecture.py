"""The shape of the package (issue 22): no import cycle among ftctrl's modules (static imports,
function-level ones included), no module over 500 lines and no function over 80, except the
known offenders listed below; a new offender fails here."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "ftctrl"
MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 80

# Known offenders, each with why it is still here. Remove an entry when it is fixed; the test
# also fails when an entry no longer offends (so the list only shrinks).
ALLOWED_CYCLES: set[frozenset] = set()
ALLOWED_MODULES = {
    "ftctrl/outputs.py": "the output directory's safety rules, one concern (not split here)",
    "ftctrl/gap.py": "the ladder, its rungs' changes and gap.json (not split here)",
    "ftctrl/plotting.py": "every figure of ftctrl plot, the only module that imports matplotlib (not split here)",
}
ALLOWED_FUNCTIONS = {
    "ftctrl/report/findings.py:findings": "the README findings text, one paragraph after another",
    "ftctrl/report/findings.py:physics": "the README findings text of the robot",
    "ftctrl/plants/mujoco/batch.py:__init__": "the batch's per-member constants (not split here)",
    "ftctrl/plants/mujoco/plant.py:__init__": "the plant's set-up (not split here)",
    "ftctrl/plants/mujoco/batch.py:step": "the batched physics step, kept in one piece for speed",
    "ftctrl/plotting.py:plot_sensitivity": "one figure",
    "ftctrl/plotting.py:plot_sweep": "one figure",
}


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
    found = set(cycles(import_graph()))
    assert found <= ALLOWED_CYCLES, sorted(sorted(c) for c in found - ALLOWED_CYCLES)
    assert ALLOWED_CYCLES <= found, f"no longer a cycle, remove it from ALLOWED_CYCLES: {ALLOWED_CYCLES - found}"


def _sizes():
    modules, functions = {}, {}
    for p in sorted(PKG.rglob("*.py")):
        rel = str(p.relative_to(ROOT))
        text = p.read_text()
        modules[rel] = len(text.splitlines())
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                key = f"{rel}:{node.name}"
                functions[key] = max(functions.get(key, 0), node.end_lineno - node.lineno + 1)
    return modules, functions


def test_no_new_module_over_500_lines_or_function_over_80():
    modules, functions = _sizes()
    big = {m: n for m, n in modules.items() if n > MAX_MODULE_LINES}
    long = {f: n for f, n in functions.items() if n > MAX_FUNCTION_LINES}
    assert set(big) <= set(ALLOWED_MODULES), {m: n for m, n in big.items() if m not in ALLOWED_MODULES}
    assert set(long) <= set(ALLOWED_FUNCTIONS), {f: n for f, n in long.items() if f not in ALLOWED_FUNCTIONS}
    fixed = (set(ALLOWED_MODULES) & set(modules)) - set(big), (set(ALLOWED_FUNCTIONS) & set(functions)) - set(long)
    assert fixed == (set(), set()), f"no longer over the limit, remove from the allow-lists: {fixed}"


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

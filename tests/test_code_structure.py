"""The package's own structure: no import cycles (a lazy import inside a function counts: it
only hides one), no private name imported from another module, and no module but the light
model asking a light what type it is."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import lesson_app
from lesson_app.steps import all_steps

ROOT = Path(lesson_app.__file__).parent


def _modules() -> dict[str, Path]:
    out = {}
    for path in ROOT.rglob("*.py"):
        parts = path.relative_to(ROOT.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def _imports(path: Path, modules: dict) -> list[tuple[str, str]]:
    """(module, name) for every lesson_app import in the file, at any depth."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("lesson_app"):
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                out.append((sub, "") if sub in modules else (node.module, alias.name))
        elif isinstance(node, ast.Import):
            out += [(a.name, "") for a in node.names if a.name.startswith("lesson_app")]
    return out


def _cycles(graph: dict[str, set]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles_even_behind_lazy_imports():
    modules = _modules()
    graph = {m: {t for t, _ in _imports(p, modules) if t in modules and t != m} for m, p in modules.items()}
    assert _cycles(graph) == []
    # The check itself finds a cycle when there is one.
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_private_name_is_imported_from_another_module():
    modules = _modules()
    private = [(m, f"{t}.{name}") for m, p in modules.items() for t, name in _imports(p, modules)
               if name.startswith("_")]
    assert private == []


def test_no_private_attribute_is_read_from_outside_its_class():
    """`module._name` or `obj._name` in the engine is another module's or object's inside: only
    `self._x` and `cls._x` (and super()'s, and IPython's `_repr_*_` protocol) may be read."""
    found = []
    for module, path in _modules().items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not (isinstance(node, ast.Attribute) and node.attr.startswith("_")) or node.attr.startswith("__"):
                continue
            owner = node.value
            if isinstance(owner, ast.Name) and owner.id in ("self", "cls"):
                continue
            if isinstance(owner, ast.Call) and isinstance(owner.func, ast.Name) and owner.func.id == "super":
                continue
            if node.attr.startswith("_repr_") and node.attr.endswith("_"):
                continue
            found.append(f"{module}:{node.lineno}: {ast.unparse(node)}")
    assert found == []


def test_the_tests_read_no_private_name_of_the_project():
    """The tests use the project as its modules offer it: no `module._name` or `obj._name` but on
    self and cls, and the standard library's own that have no public form (os._exit after a
    fork; argparse's list of a parser's actions); no `from lesson_app... import _name`."""
    stdlib = {"_exit", "_actions", "_SubParsersAction"}
    found = []
    for path in sorted(Path(__file__).parent.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__")
                    and node.attr not in stdlib
                    and not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"))):
                found.append(f"{path.name}:{node.lineno}: {ast.unparse(node)}")
            if (isinstance(node, ast.ImportFrom) and (node.module or "").startswith("lesson_app")
                    and any(a.name.startswith("_") for a in node.names)):
                found.append(f"{path.name}:{node.lineno}: {ast.unparse(node)}")
    assert found == []


def test_only_the_light_model_switches_on_a_lights_type():
    """Whatever differs between light types is a method or attribute of its class
    (lights/types.py): its frustum, uniforms, extent and ray-cast samples."""
    switch = re.compile(r"\.type\s*(==|!=|in\b|not in\b)|type\s*=\s*[\"'](directional|spot|point|rect|environment)[\"']")
    found = [f"{p.relative_to(ROOT)}:{i}" for m, p in _modules().items() if not m.endswith("lights.types")
             for i, line in enumerate(p.read_text().splitlines(), 1)
             if switch.search(line) and "light" in line.lower()]
    assert found == []


def test_nothing_cites_a_file_outside_the_repository():
    """The lecture and the design the code follows are the project's own (docs/lecture.md and
    the docs beside it): no source, step, shader, test or document points outside the checkout."""
    root = Path(__file__).resolve().parent.parent
    outside = re.compile(r"(?<![\w/.])(\.\./)+shared/|(?<![\w/])shared/(LECTURE|DESIGN)\.md")
    found = []
    for folder, patterns in (("lesson_app", ("*.py",)), ("tests", ("*.py",)), ("steps", ("*.toml",)),
                             ("glsl", ("*.glsl", "*.frag", "*.vert", "*.comp", "*.geom")),
                             ("docs", ("*.md", "*.ipynb"))):
        for pattern in patterns:
            for path in (root / folder).rglob(pattern):
                if path.name == "test_code_structure.py":
                    continue
                for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
                    if outside.search(line):
                        found.append(f"{path.relative_to(root)}:{n}")
    for n, line in enumerate((root / "README.md").read_text(encoding="utf-8").splitlines(), 1):
        if outside.search(line):
            found.append(f"README.md:{n}")
    assert not found, found
    lecture = (root / "docs" / "lecture.md").read_text(encoding="utf-8")
    for slide in sorted({s.slide for s in all_steps() if not s.slide.startswith("after")}):
        for part in slide.split("-"):
            assert f"[{part}]" in lecture, f"docs/lecture.md has no section for slide {part}"


def _knob_names_read(path: Path, names: set) -> set:
    """The knob names a module reads or sets by name: `x["name"]`, `x.get("name")`,
    `"name" in x`, `knobs_read=(...)` and dict keys."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Subscript) and isinstance(node.slice, ast.Constant):
            found.add(node.slice.value)
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "get"
              and node.args and isinstance(node.args[0], ast.Constant)):
            found.add(node.args[0].value)
        elif isinstance(node, ast.Compare) and isinstance(node.left, ast.Constant) and any(
                isinstance(o, (ast.In, ast.NotIn)) for o in node.ops):
            found.add(node.left.value)
        elif isinstance(node, ast.keyword) and node.arg == "knobs_read" and isinstance(node.value, ast.Tuple):
            found |= {e.value for e in node.value.elts if isinstance(e, ast.Constant)}
        elif isinstance(node, ast.Dict):
            found |= {k.value for k in node.keys if isinstance(k, ast.Constant)}
    return {f for f in found if isinstance(f, str) and f in names}


def test_the_engine_reads_the_knobs_its_table_names_and_no_others():
    """engine_knobs.ENGINE_KNOBS is complete: every knob name the engine's modules (passes,
    lights, GPU, scene, reference, renderer, graph, jobs) read or set is in it, so that a step
    declaring one is checked against what the engine expects; and each entry is read somewhere."""
    from lesson_app.engine_knobs import ENGINE_KNOBS

    names = set().union(*[set(s.knobs) for s in all_steps()]) | set(ENGINE_KNOBS)
    engine = [*ROOT.glob("passes/*.py"), *ROOT.glob("lights/**/*.py"), *ROOT.glob("gpu/*.py"),
              *ROOT.glob("scene/*.py"), *ROOT.glob("reference/*.py"),
              ROOT / "renderer.py", ROOT / "graph.py", ROOT / "headless.py"]
    read = {}
    for path in engine:
        for name in _knob_names_read(path, names):
            read.setdefault(name, []).append(path.name)
    assert {n: r for n, r in read.items() if n not in ENGINE_KNOBS} == {}
    assert set(ENGINE_KNOBS) <= set(read), set(ENGINE_KNOBS) - set(read)

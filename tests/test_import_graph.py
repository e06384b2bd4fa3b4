"""The layout of ``thesislib`` as a whole: no import circle between its modules, and no module too
long to read as one idea.

**The import graph.** Every ``.py`` file under ``thesislib/`` is a node, named by its dotted module
(a package by its own name: the node of ``thesislib/traffic/__init__.py`` is ``thesislib.traffic``).
It is read with :mod:`ast`, nothing imported. Every ``import`` statement of a module is an edge,
wherever it stands: at module level, or inside a function, a method or a class body (an import
inside a function runs later, but it is still a dependency, and two modules that import each other
that way are still one idea split in two: ``thesislib.traffic.sim.frames`` and ``.poses`` were).
The targets are resolved as Python does:

- a relative import from the importer's package (``from ...stats import compare`` in
  ``thesislib.traffic.distance.report`` is ``thesislib.stats``);
- ``from package import name`` where ``package.name`` is a module (``from thesislib import jobs``)
  is an import of that submodule; any other name is an import of ``package`` itself, that is of its
  ``__init__`` (``from ..distance import evaluate`` is ``thesislib.traffic.distance``);
- importing ``a.b.c`` also runs the ``__init__`` of every package above it, and those are edges
  too, except the packages above the importer itself (they have run before it, or are running: a
  module of a package never re-runs that package's ``__init__``, which may import it in turn).

**Lazy re-exports**, the one pattern to decide. A package's ``__init__`` that hands its public names
to :func:`thesislib.lazy.exports` (PEP 562 ``__getattr__``) imports each name's module only when the
name is first read, after the ``__init__`` has run to its end. So the names of that mapping are not
edges of the ``__init__``: a submodule that imports its own package (``from thesislib.traffic import
VehiclePairs`` inside ``thesislib.traffic``) and is re-exported by it lazily closes no circle. The
import is not dropped either: ``from package import name`` of a lazily exported name is an edge to
the module that defines the name (besides the ``__init__``), since reading it imports that module,
so a circle through a lazy export is still found (``a`` imports ``b``, ``b`` imports
``package.X``, which is ``a``'s). Whatever the ``__init__`` imports with an ``import`` statement, at
module level or inside a function, is an edge like any other: a submodule that imports its package
whose ``__init__`` imports it back (``from .module import X``: an eager re-export) is a circle.

**The size of a module.** No ``.py`` file under ``thesislib/`` or ``book/_ext/`` has more than
:data:`MAX_LINES` lines, except those of :data:`LONGER` (``thesislib/stats.py``, one statistical
procedure whose parts are read together).
"""

from __future__ import annotations

import ast
import shutil
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "thesislib"
MAX_LINES = 500
LONGER = {"thesislib/stats.py"}


def _modules(root: Path) -> dict[str, Path]:
    """Every module of ``root/thesislib``: dotted name -> file (a package: its ``__init__``)."""
    found = {}
    for path in sorted((root / PACKAGE).rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
        parts = list(path.relative_to(root).with_suffix("").parts)
        found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


def _lazy_exports(tree: ast.Module, package: str) -> dict[str, str]:
    """The names a package's ``__init__`` hands to :func:`thesislib.lazy.exports`, each with the
    dotted module that defines it: the dict literal passed as ``exports``' second argument."""
    literals = {t.id: node.value for node in tree.body if isinstance(node, ast.Assign)
                for t in node.targets if isinstance(t, ast.Name) and isinstance(node.value, ast.Dict)}
    names = {}
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Call) and getattr(node.func, "id", getattr(node.func, "attr", None)) == "exports"
                and len(node.args) == 2):
            continue
        mapping = literals.get(node.args[1].id) if isinstance(node.args[1], ast.Name) else node.args[1]
        if not isinstance(mapping, ast.Dict):
            continue
        for key, value in zip(mapping.keys, mapping.values):
            level = len(value.value) - len(value.value.lstrip("."))
            names[key.value] = _resolve(package, level, value.value.lstrip(".") or None)
    return names


def _resolve(package: str, level: int, module: str | None) -> str:
    """The dotted target of ``from <level dots><module> import ...`` written in ``package``."""
    if not level:
        return module or ""
    parts = package.split(".")
    base = ".".join(parts[:len(parts) - level + 1])
    return f"{base}.{module}" if module else base


def _where(node: ast.AST, parents: dict) -> str:
    """``line N, module level`` or ``line N, in f``: where an import statement stands."""
    scope, up = "module level", parents.get(node)
    while up is not None:
        if isinstance(up, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            scope = f"in {up.name}"
            break
        up = parents.get(up)
    return f"line {node.lineno}, {scope}"


def import_graph(root: Path = ROOT) -> nx.DiGraph:
    """The directed graph thesislib module -> thesislib module of the rules above; each edge has
    ``where``: the importer's statements that make it (``line 21, module level``)."""
    modules = _modules(root)
    trees = {name: ast.parse(path.read_text(encoding="utf-8"), str(path)) for name, path in modules.items()}
    lazy = {name: _lazy_exports(tree, name) for name, tree in trees.items() if modules[name].name == "__init__.py"}
    graph = nx.DiGraph()
    graph.add_nodes_from(modules)

    def known(name: str) -> str | None:  # the module itself, or the nearest package above it that is one
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    for importer, tree in trees.items():
        package = importer if modules[importer].name == "__init__.py" else importer.rpartition(".")[0]
        above_importer = {".".join(importer.split(".")[:k]) for k in range(1, importer.count(".") + 2)}
        parents = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}
        for node in ast.walk(tree):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(package, node.level, node.module)
                for alias in node.names:
                    if f"{base}.{alias.name}" in modules:  # a submodule
                        targets.append(f"{base}.{alias.name}")
                    else:
                        targets.append(base)
                        if alias.name in lazy.get(base, {}):  # reading it imports its module
                            targets.append(lazy[base][alias.name])
            for target in targets:
                if target.split(".")[0] != PACKAGE or known(target) is None:
                    continue
                target = known(target)
                # the packages above the target run first, but not those above the importer
                for k in range(1, target.count(".") + 2):
                    head = ".".join(target.split(".")[:k])
                    if head in modules and (head == target or head not in above_importer):
                        where = graph.edges[importer, head]["where"] if graph.has_edge(importer, head) else []
                        graph.add_edge(importer, head, where=list(dict.fromkeys([*where, _where(node, parents)])))
    return graph


def _describe(graph: nx.DiGraph, cycle: list[str]) -> str:
    steps = [f"{a} -> {b} ({'; '.join(graph.edges[a, b]['where'])})" for a, b in zip(cycle, [*cycle[1:], cycle[0]])]
    return " -> ".join([*cycle, cycle[0]]) + ":\n    " + "\n    ".join(steps)


def cycles(graph: nx.DiGraph, limit: int = 20) -> list[list[str]]:
    """Up to ``limit`` import circles of ``graph``, the shortest first."""
    found = []
    for cycle in nx.simple_cycles(graph):
        found.append(cycle)
        if len(found) >= 10 * limit:
            break
    return sorted(found, key=len)[:limit]


def test_thesislib_has_no_import_cycle():
    graph = import_graph()
    assert graph.number_of_nodes() > 50 and graph.number_of_edges() > 100  # the package was read
    found = cycles(graph)
    assert not found, ("import cycle(s) between thesislib modules; move the shared piece to where it belongs "
                       "(or to a small module of its own):\n" + "\n".join(_describe(graph, c) for c in found))


def test_the_graph_resolves_relative_and_submodule_imports():
    graph = import_graph()
    # relative, at module level; a submodule named by "from package import name"; inside a function
    assert graph.has_edge("thesislib.traffic.distance.report", "thesislib.traffic.distance.evaluation")
    assert graph.has_edge("thesislib.traffic.sim.frames", "thesislib.shards")
    assert any("in " in w for w in graph.edges["thesislib.traffic.sim.frames", "thesislib.traffic.sim.poses"]["where"])
    # an import of a package's name is one of its __init__; the packages above the importer are not edges
    assert graph.has_edge("thesislib.traffic.views.report", "thesislib.traffic.distance")
    assert not graph.has_edge("thesislib.traffic.sim.frames", "thesislib.traffic")


def _tree(root: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)
    return root


LAZY_INIT = 'from ..lazy import exports\n_LAZY = {"X": ".a"}\n__getattr__, __dir__ = exports(__name__, _LAZY)\n'


@pytest.mark.parametrize("init, a, b, circle", [
    # a submodule imports its package, which re-exports it lazily: no circle
    (LAZY_INIT, "from thesislib.p import Z\nX = 1\n", "", None),
    (LAZY_INIT, "from . import b\nX = 1\n", "def f():\n    from thesislib.p import X\n", ["p.a", "p.b"]),
    # the package's __init__ imports it at once (an eager re-export): a circle
    ("from .a import X\n", "def f():\n    from thesislib.p import Z\nX = 1\n", "", ["p", "p.a"]),
    # an import inside a function of the __init__ is an edge too
    ("def f():\n    from .a import X\n", "from thesislib.p import Z\n", "", ["p", "p.a"]),
])
def test_the_lazy_rule(tmp_path, init, a, b, circle):
    """The rule of the module's docstring on a made-up package ``thesislib.p``: a lazy export is no
    edge of the ``__init__``, an import of a lazily exported name is one to its module."""
    root = _tree(tmp_path, {"thesislib/__init__.py": "", "thesislib/lazy.py": "def exports(p, n):\n    pass\n",
                            "thesislib/p/__init__.py": init, "thesislib/p/a.py": a, "thesislib/p/b.py": b})
    found = cycles(import_graph(root))
    assert [sorted(c) for c in found] == ([] if circle is None else [sorted(f"thesislib.{m}" for m in circle)])


def test_the_check_finds_the_frames_poses_circle_when_it_is_put_back(tmp_path):
    """The circle this test was written against: the pose sets took a camera's pose vector from the
    frames, which import the pose sets inside their functions."""
    shutil.copytree(ROOT / PACKAGE, tmp_path / PACKAGE, ignore=shutil.ignore_patterns("__pycache__"))
    poses = tmp_path / PACKAGE / "traffic" / "sim" / "poses.py"
    text = poses.read_text()
    assert "from .pose_vectors import camera_from_vector, pose_vector" in text
    poses.write_text(text.replace("from .pose_vectors import", "from .frames import"))
    graph = import_graph(tmp_path)
    pair = ["thesislib.traffic.sim.frames", "thesislib.traffic.sim.poses"]
    (circle,) = [c for c in cycles(graph) if sorted(c) == pair]
    message = _describe(graph, circle)
    assert "in _make_shard" in message and "module level" in message


def test_no_module_is_longer_than_the_limit():
    lengths = {path.relative_to(ROOT).as_posix(): len(path.read_text(encoding="utf-8").splitlines())
               for folder in ("thesislib", "book/_ext") for path in (ROOT / folder).rglob("*.py")
               if "__pycache__" not in path.parts}
    assert lengths and LONGER <= set(lengths)
    long = {path: n for path, n in sorted(lengths.items()) if n > MAX_LINES and path not in LONGER}
    assert not long, (f"modules over {MAX_LINES} lines; split each by what it does into modules of one idea: "
                      + ", ".join(f"{path} ({n})" for path, n in long.items()))

"""Which thesislib source files a module depends on, and one hash of them.

The caches of generated data (simulated scenes, traffic frames) are keyed on the code that makes
them. Listing those files by hand goes stale the first time a generator starts to import another
module (the traffic frames' key once left out the camera that projects their boxes), so the list
is read from the code itself: the ``import`` statements that run when a module is imported,
followed through thesislib (relative and absolute imports, package ``__init__`` files included),
parsed with :mod:`ast` without importing anything. Imports inside functions are left out: they run
only when called (the results writer's look-up of the profiles, say), and following them would tie
the data caches to modules that do not make the data. A job's key (:func:`call_digest`) follows
them too, since a job runs its function.
"""

from __future__ import annotations

import ast
import functools
import hashlib
from pathlib import Path

PACKAGE = "thesislib"
_ROOT = Path(__file__).resolve().parent.parent  # the folder that holds the package


# Modules that write, name and check results and data but compute nothing in them: an edit there
# (a provenance field, a docstring) neither remakes the data sets nor marks results as older.
# environment.py names the libraries and kernels in the cache keys (the keys change with them, not
# with its source).
INFRASTRUCTURE = ("thesislib/__init__.py", "thesislib/results.py", "thesislib/shards.py", "thesislib/codehash.py",
                  "thesislib/profiles.py", "thesislib/options.py", "thesislib/style.py", "thesislib/jobs.py",
                  "thesislib/environment.py")


def _module_file(name: str, root: Path) -> Path | None:
    """The source file of the dotted module ``name`` (a package's ``__init__``, which Python
    prefers, or a module)."""
    base = root.joinpath(*name.split("."))
    for path in (base / "__init__.py", base.with_suffix(".py")):
        if path.is_file():
            return path
    return None


def _executed(tree: ast.AST):
    """The nodes that run when the module is imported: everything but the bodies of functions
    (an import inside a function runs only when it is called; it is not followed)."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            continue
        yield node
        yield from _executed(node)


def _imports(path: Path, name: str, root: Path, inner: bool = False) -> set[str]:
    """Dotted names of the thesislib modules that ``path`` (module ``name``) imports when it is
    imported (with ``inner``: also inside its functions)."""
    is_package = path.name == "__init__.py"
    package = name if is_package else name.rpartition(".")[0]
    found = set()
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    for node in ast.walk(tree) if inner else _executed(tree):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == PACKAGE}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1])
                target = f"{base}.{node.module}" if node.module else base
            else:
                target = node.module or ""
            if target.split(".")[0] != PACKAGE:
                continue
            found.add(target)
            for alias in node.names:  # "from . import x" may name a submodule
                if _module_file(f"{target}.{alias.name}", root) is not None:
                    found.add(f"{target}.{alias.name}")
    # importing a.b.c runs a/__init__ and a/b/__init__ first
    return found | {".".join(t.split(".")[:k]) for t in found for k in range(1, len(t.split(".")))}


def source_files(module: str, root: str | Path | None = None, calls: bool = False) -> list[Path]:
    """Every thesislib source file that importing ``module`` (dotted name) would run, sorted; with
    ``calls``, also every file that calling its functions may import (imports inside functions
    followed too, except through the :data:`INFRASTRUCTURE` modules, which compute nothing)."""
    root = Path(root) if root is not None else _ROOT
    seen: dict[str, Path] = {}
    todo = [module]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        path = _module_file(name, root)
        if path is None:
            raise ValueError(f"module must be a thesislib module with a source file; no file for {name!r}")
        seen[name] = path
        inner = calls and path.relative_to(root).as_posix() not in INFRASTRUCTURE
        stat = path.stat()
        todo += sorted(_parsed_imports(path, stat.st_mtime_ns, stat.st_size, name, root, inner) - set(seen))
    return sorted(seen.values())


@functools.lru_cache(maxsize=4096)
def _parsed_imports(path: Path, mtime_ns: int, size: int, name: str, root: Path, inner: bool) -> frozenset:
    """:func:`_imports`, parsed once per version of the file (its modification time and size)."""
    return frozenset(_imports(path, name, root, inner))


def source_digest(module: str, root: str | Path | None = None, calls: bool = False) -> str:
    """sha256 of the paths and contents of :func:`source_files` of ``module`` (with ``calls``: of
    what calling it may run), the :data:`INFRASTRUCTURE` modules left out."""
    root = Path(root) if root is not None else _ROOT
    digest = hashlib.sha256()
    for path in source_files(module, root, calls):
        if path.relative_to(root).as_posix() in INFRASTRUCTURE:
            continue
        digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def notebook_sources(notebook, root: str | Path | None = None) -> list[Path]:
    """Every thesislib source file a notebook's code cells import (followed as
    :func:`source_files` does), from the ``.ipynb`` file ``notebook``."""
    import json

    root = Path(root) if root is not None else _ROOT
    cells = json.loads(Path(notebook).read_text(encoding="utf-8"))["cells"]
    names = set()
    for cell in cells:
        if cell.get("cell_type") != "code":
            continue
        source = cell["source"] if isinstance(cell["source"], str) else "".join(cell["source"])
        try:
            tree = ast.parse(source)
        except SyntaxError:  # a cell with IPython magics: its imports are found by no parser
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names |= {a.name for a in node.names if a.name.split(".")[0] == PACKAGE}
            elif isinstance(node, ast.ImportFrom) and not node.level and (node.module or "").split(".")[0] == PACKAGE:
                names.add(node.module)
                names |= {f"{node.module}.{a.name}" for a in node.names
                          if _module_file(f"{node.module}.{a.name}", root) is not None}
    return sorted({path for name in names for path in source_files(name, root)})


def notebook_code_hash(notebook) -> str:
    """sha256 (16 hex digits) of a notebook's code cells other than its parameters cell: the
    notebook's own part of the code that made a result (its parameters are in the result)."""
    import json

    cells = json.loads(Path(notebook).read_text(encoding="utf-8"))["cells"]
    text = "\0".join((c["source"] if isinstance(c["source"], str) else "".join(c["source"])) for c in cells
                     if c.get("cell_type") == "code" and "parameters" not in c.get("metadata", {}).get("tags", []))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def tree_hash(root: str | Path, salt: str = "") -> str:
    """sha256 (16 hex digits) of every file under ``root/thesislib`` (paths and contents) and
    ``salt``: the executed notebooks' key (tools/execute_notebooks.py), which any change of the package
    must change."""
    root = Path(root)
    digest = hashlib.sha256(salt.encode() + b"\n")
    for path in sorted((root / PACKAGE).rglob("*")):
        if path.is_file() and "__pycache__" not in path.parts:
            digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]



def call_digest(function) -> str:
    """sha256 of the code a call of ``function`` may run: every thesislib module its module imports,
    at import time or inside any function, followed to the end (:func:`source_digest` with
    ``calls``). A job's key uses it, so that an edit to a module that a job imports only when it
    runs (a helper's import inside its body) still moves the job's folder."""
    return source_digest(function.__module__, calls=True)

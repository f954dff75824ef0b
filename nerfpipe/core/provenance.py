"""Which code a stage runs: the import closure of its script within nerfpipe, and a digest of those files.

The closure is computed from the source (``ast``), without importing anything: every ``import`` anywhere in a
module (also inside functions) counts, and importing ``a.b.c`` also runs ``a/__init__.py`` and ``a/b/__init__.py``
(unless such a file holds nothing but its docstring).
The deps test checks that dvc.yaml declares every file of a stage's closure; the trainer folds the digest into its
resume fingerprint, so a checkpoint written by other code is never resumed.
"""
from __future__ import annotations

import ast
import hashlib
import sys
from functools import lru_cache
from pathlib import Path

PACKAGE = "nerfpipe"
REPO_ROOT = Path(__file__).resolve().parents[2]      # nerfpipe/core/provenance.py -> the checkout


def module_file(name: str, root: Path = REPO_ROOT) -> Path | None:
    """The source file of module ``name`` (``a.b`` -> a/b.py or a/b/__init__.py) under ``root``, or None."""
    base = root.joinpath(*name.split("."))
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def _module_name(path: Path, root: Path) -> str:
    rel = path.resolve().relative_to(root.resolve()).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


@lru_cache(maxsize=None)
def _imports(path: Path, root: Path) -> frozenset[str]:
    """Absolute names of the modules ``path`` imports (candidates; non-modules are filtered by the caller)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    me = _module_name(path, root)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base_parts = package.split(".")
                base_parts = base_parts[:len(base_parts) - (node.level - 1)]
                base = ".".join(p for p in base_parts + ([node.module] if node.module else []) if p)
            else:
                base = node.module or ""
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names)   # `from pkg import submodule`
    return frozenset(found)


@lru_cache(maxsize=None)
def runs_code(path: Path) -> bool:
    """False for a package ``__init__.py`` that holds only its docstring: importing it runs no code, so no result
    depends on it (the layers' ``__init__`` files describe the layer and nothing else)."""
    if path.name != "__init__.py":
        return True
    body = ast.parse(path.read_text(), filename=str(path)).body
    return not (len(body) <= 1 and all(isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant) for n in body))


def import_closure(entry: str | Path, root: Path = REPO_ROOT, package: str = PACKAGE) -> list[Path]:
    """Every file of ``package`` that running ``entry`` (a script or module file) imports, directly or not; package
    ``__init__`` files that run no code (:func:`runs_code`) are left out."""
    root = Path(root).resolve()
    todo, seen = [Path(entry).resolve()], set()
    closure: set[Path] = set()
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for name in _imports(path, root):
            if name != package and not name.startswith(package + "."):
                continue
            parts = name.split(".")
            for k in range(1, len(parts) + 1):       # parent packages run their __init__ first
                f = module_file(".".join(parts[:k]), root)
                if f is not None and f.resolve() not in closure and runs_code(f.resolve()):
                    closure.add(f.resolve())
                    todo.append(f.resolve())
    return sorted(closure)


def code_digest(entry: str | Path, root: Path = REPO_ROOT) -> str:
    """sha256 of ``entry`` and every file of its import closure (paths relative to ``root``, and contents)."""
    root = Path(root).resolve()
    h = hashlib.sha256()
    for f in [Path(entry).resolve(), *import_closure(entry, root)]:
        h.update(str(f.relative_to(root) if f.is_relative_to(root) else f.name).encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def running_code_digest() -> str:
    """The digest of the script or module this process runs (``python -m stages.x`` or ``python stages/x.py``)."""
    main = sys.modules.get("__main__")
    entry = getattr(main, "__file__", None)
    if entry is None:
        return code_digest(REPO_ROOT / PACKAGE / "training" / "trainer.py")
    return code_digest(entry)

"""Where numba caches plasticrl's compiled kernels, without touching numba's configuration for anyone else.

numba invalidates a cached kernel only when *its own* file changes, but our kernels inline functions
from other modules (the population kernel compiles in every task's ``step``). After an edit or a
``git pull`` that touches only ``envs/acrobot.py``, numba's in-tree cache would silently serve the old
dynamics. So plasticrl's kernels are cached under a folder keyed on a hash of the kernel sources
(:func:`kernel_files`: the modules of :data:`KERNEL_SOURCES` that define jitted code or numba types, and those they
import), not of the whole package: an edit to a job, the report, the CLI or a Python-only module keeps every compiled
kernel (:func:`kernel_cache_dir`; ``tests/test_cache.py`` checks that every jitted function lives there).

Scope. numba has no per-function cache setting; it asks a list of *locator* classes, in order, where
each cached function goes. :func:`install` puts one locator in front of that list which answers only
for functions defined in plasticrl's own files and passes on every other function, so a user's
``@njit(cache=True)`` in the same process (a notebook) is cached exactly where numba would put it
without plasticrl. ``numba.config.CACHE_DIR`` is never changed, and a user who sets
``NUMBA_CACHE_DIR`` gets numba's own behaviour for our kernels too. The locator list is a private
attribute of numba (``numba.core.caching.CacheImpl._locator_classes``); if a numba release moves it,
:func:`install` does nothing and numba's in-tree cache is used.
"""

import hashlib
import os
from functools import lru_cache
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent.parent  # the package (plasticrl/), not runtime/


#: Where the compiled kernels' sources live: these folders and files of the package (relative to it).
KERNEL_SOURCES = ("kernels", "engine", "gym", "sarsa", "errors.py")
#: A decorator naming one of these marks a module as numba's: a jitted function or a numba extension (a type, its
#: lowering or boxing).
_NUMBA_WORDS = ("jit", "overload", "intrinsic", "typeof", "lower", "unbox", "box", "register_model")


def _numba_decorated(tree) -> bool:
    import ast

    return any(isinstance(node, (ast.FunctionDef, ast.ClassDef)) and
               any(w in ast.unparse(d) for d in node.decorator_list for w in _NUMBA_WORDS) for node in ast.walk(tree))


def _package_imports(tree, names: dict) -> set:
    """The package's files that ``tree`` imports (module-level or deferred; ``from plasticrl.x import y`` names
    ``plasticrl.x`` and, where it is a module, ``plasticrl.x.y``)."""
    import ast

    found = set()
    for node in ast.walk(tree):
        mods = []
        if isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").startswith("plasticrl"):
            mods = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            mods = [a.name for a in node.names if a.name.startswith("plasticrl")]
        for mod in mods:
            while mod not in names and "." in mod:
                mod = mod.rpartition(".")[0]
            if mod in names:
                found.add(names[mod])
    return found


def kernel_files(root: Path) -> list[Path]:
    """The files the compiled kernels are made of, sorted: under :data:`KERNEL_SOURCES`, each module with a
    numba-decorated function or class and every module of those folders it imports, and so on. A module of those
    folders that no kernel reads (``GymSimulator``'s Python loop, the deep policy's settings) is left out, so an
    edit to it keeps every compiled kernel."""
    import ast

    root = Path(root)
    candidates = []
    for name in KERNEL_SOURCES:
        p = root / name
        candidates += sorted(p.rglob("*.py")) if p.is_dir() else ([p] if p.is_file() else [])
    trees = {p: ast.parse(p.read_bytes()) for p in candidates}
    names = {".".join(p.relative_to(root.parent).with_suffix("").parts).removesuffix(".__init__"): p for p in candidates}
    keep = {p for p, tree in trees.items() if _numba_decorated(tree)}
    todo = list(keep)
    while todo:
        for q in _package_imports(trees[todo.pop()], names) - keep:
            keep.add(q)
            todo.append(q)
    return sorted(keep)


@lru_cache(maxsize=None)
def _source_digest(root: Path) -> str:
    digest = hashlib.sha256()
    for path in kernel_files(root):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def kernel_cache_dir(package_dir: Path | None = None) -> Path:
    """The cache folder of this version of the kernel sources: ``$XDG_CACHE_HOME/plasticrl/numba/<hash>``."""
    root = PACKAGE_DIR if package_dir is None else Path(package_dir).resolve()
    digest = _source_digest(root) if package_dir is None else _source_digest.__wrapped__(root)
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "plasticrl" / "numba"
    return base / digest


def install() -> bool:
    """Put :class:`PlasticrlLocator` first in numba's locator list (once); ``False`` where numba has no such list."""
    from numba.core import caching

    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    classes = getattr(impl, "_locator_classes", None)
    base = getattr(caching, "_SourceFileBackedLocatorMixin", None)
    if not isinstance(classes, list) or base is None:
        return False
    locator = _make_locator(caching, base)
    if not any(getattr(c, "__name__", "") == locator.__name__ for c in classes):
        classes.insert(0, locator)
    return True


def _make_locator(caching, mixin):
    class PlasticrlLocator(mixin, caching._CacheLocator):
        """Caches functions of plasticrl's own files under :func:`kernel_cache_dir`; passes on all others."""

        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            rel = Path(py_file).resolve().relative_to(PACKAGE_DIR)
            self._cache_path = str(kernel_cache_dir() / rel.parent)

        def get_cache_path(self):
            return self._cache_path

        @classmethod
        def from_function(cls, py_func, py_file):
            if os.environ.get("NUMBA_CACHE_DIR"):  # the user's own choice wins
                return None
            try:
                Path(py_file).resolve().relative_to(PACKAGE_DIR)
            except (ValueError, OSError):
                return None  # not one of ours
            return super().from_function(py_func, py_file)

    return PlasticrlLocator

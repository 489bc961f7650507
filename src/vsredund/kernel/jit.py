"""numba (a dependency of vsredund); where it cannot be imported, the kernel runs on the numpy reference.

``njit`` compiles with numba's on-disk cache, so a fresh process loads the machine code instead of compiling
again. numba stamps a cached function with the hash of the one file defining it, but a kernel function inlines
what it calls from other files (loop.py inlines blocks.py, which reads constants and the sigmoid of
control/): an edit there alone would leave stale machine code in use. So every kernel function is stamped
instead with :data:`SOURCES_HASH`, the hash of the kernel's files and of every vsredund module they import,
transitively (:func:`kernel_sources`): any edit to one of them recompiles the kernel once.
"""

from __future__ import annotations

import functools
import hashlib
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

numba: Any  # the module, or None without it (typed Any: numba ships no type information)
try:
    import numba
except ImportError:  # the fallback is tested by hiding numba from the import system
    numba = None

NUMBA_AVAILABLE = numba is not None
FALLBACK_MESSAGE = (
    "vsredund: numba cannot be imported (a dependency of vsredund: reinstall vsredund): the compiled engine "
    "runs on the numpy reference"
)
_PACKAGE_DIR = Path(__file__).resolve().parent.parent  # src/vsredund
# the modules holding jitted code; the hash follows their vsredund imports from here
_KERNEL_MODULES = ("vsredund.kernel.jit", "vsredund.kernel.codes", "vsredund.kernel.blocks", "vsredund.kernel.loop")


def _module_file(name: str) -> Path | None:
    """The source file of vsredund module `name` (a package: its __init__.py), None when it has none."""
    parts = name.split(".")[1:]
    path = _PACKAGE_DIR.joinpath(*parts)
    for candidate in (path.with_suffix(".py"), path / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


# `import vsredund.x` or `from vsredund.x import (a, b ...)`: a regular expression, several times faster
# than parsing the files (this runs at every start-up that loads the kernel)
_IMPORT = re.compile(
    r"^[ \t]*(?:import[ \t]+(vsredund[\w.]*)|from[ \t]+(vsredund[\w.]*)[ \t]+import[ \t]+(\([^)]*\)|.*))", re.M
)


def _vsredund_imports(path: Path) -> set[str]:
    """The vsredund modules `path` imports (``from vsredund.x import y`` may name a module y of package x)."""
    names: set[str] = set()
    for module, package, items in _IMPORT.findall(path.read_text(encoding="utf-8")):
        if module:
            names.add(module)
        else:
            names.add(package)
            names.update(f"{package}.{item.split()[0]}" for item in items.strip("()").split(",") if item.strip())
    return names


def kernel_sources() -> list[Path]:
    """The kernel's source files and those of every vsredund module they import, transitively, sorted."""
    seen: set[Path] = set()
    todo = list(_KERNEL_MODULES)
    while todo:
        path = _module_file(todo.pop())
        if path is None or path in seen:
            continue
        seen.add(path)
        todo.extend(_vsredund_imports(path))
    return sorted(seen)


def _sources_hash() -> str:
    digest = hashlib.sha256()
    for path in kernel_sources():
        digest.update(path.relative_to(_PACKAGE_DIR).as_posix().encode())
        digest.update(hashlib.sha256(path.read_bytes()).digest())
    return digest.hexdigest()


SOURCES_HASH = _sources_hash() if NUMBA_AVAILABLE else ""


@functools.cache
def _cache_class() -> Any:
    """numba's FunctionCache with its source stamp replaced by SOURCES_HASH, in the directories numba's own
    locators choose (NUMBA_CACHE_DIR, the module's __pycache__, else the user's cache directory)."""
    from numba.core import caching

    def hashed(locator: type) -> type:
        # the stamp the index is checked against: a mismatch makes numba discard the index and recompile
        return type(f"Hashed{locator.__name__}", (locator,), {"get_source_stamp": lambda self: SOURCES_HASH})

    locators = [caching.UserProvidedCacheLocator, caching.InTreeCacheLocator, caching.UserWideCacheLocator]
    impl = type("KernelCacheImpl", (caching.CompileResultCacheImpl,), {"_locator_classes": list(map(hashed, locators))})
    return type("KernelFunctionCache", (caching.FunctionCache,), {"_impl_class": impl})


def njit(fn: Callable[..., Any]) -> Callable[..., Any]:
    """numba.njit(nogil=True, error_model="numpy") cached on disk under SOURCES_HASH when numba is importable,
    else the plain function."""
    if numba is None:
        return fn
    # error_model="numpy": IEEE division (x/0 → inf, nan) as in the numpy reference, not ZeroDivisionError
    compiled: Any = numba.njit(nogil=True, error_model="numpy")(fn)
    try:
        compiled._cache = _cache_class()(fn)  # what Dispatcher.enable_caching() (cache=True) does, our class
    except RuntimeError:  # numba's "no locator available": no writable directory, compiled in each process
        pass
    result: Callable[..., Any] = compiled
    return result


def warn_fallback() -> None:
    print(FALLBACK_MESSAGE, file=sys.stderr)

"""numba (a dependency of vsredund); where it cannot be imported, the kernel runs on the numpy reference.

``njit`` compiles with ``cache=True``: the machine code is stored next to the module (``__pycache__``), so a
fresh process loads it instead of compiling again.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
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


def njit(fn: Callable[..., Any]) -> Callable[..., Any]:
    """numba.njit(cache=True, error_model="numpy") when numba is importable, else the plain function."""
    if numba is None:
        return fn
    # error_model="numpy": IEEE division (x/0 → inf, nan) as in the numpy reference, not ZeroDivisionError
    compiled: Callable[..., Any] = numba.njit(cache=True, nogil=True, error_model="numpy")(fn)
    return compiled


def warn_fallback() -> None:
    print(FALLBACK_MESSAGE, file=sys.stderr)

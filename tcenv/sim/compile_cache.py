"""numba's on-disk cache of the compiled kernels, invalidated when any source they are compiled from changes.

numba keys a cached function on its own source file's time stamp and size. The kernel's entry points
live in one file, but are compiled from many: the chain, the sub-step and the integrators, the physics
formulas, the layout (whose indices numba freezes into the code as constants). Change one of those
alone (an upgrade of tcenv that leaves ``kernel.py`` as it was, a developer's edit) and numba would load
the old machine code. ``guard`` keeps a digest of all of them beside the cache and flushes the cached
functions when it differs.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from pathlib import Path
from types import ModuleType
from typing import Any

MARKER = "tcenv-compiled-from.sha256"  # the digest of the sources, one file per cache directory and name


def sources_digest(modules: Iterable[ModuleType]) -> str:
    """SHA-256 of the source files of ``modules`` (in the order given)."""
    h = hashlib.sha256()
    for m in modules:
        path = Path(str(m.__file__))
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def guard(name: str, dispatchers: Iterable[Any], modules: Iterable[ModuleType]) -> bool:
    """Flush the cached ``dispatchers`` if ``modules``' sources differ from those they were cached from.

    ``name`` tells this group's marker from others in the same cache directory. Returns whether the
    caches were flushed. A cache directory that cannot be written is left alone (numba then compiles
    in memory, as it does for an uncached function).
    """
    dispatchers = list(dispatchers)
    digest = sources_digest(modules)
    paths = {Path(d._cache.cache_path) for d in dispatchers}
    stale = False
    for path in paths:
        marker = path / f"{name}.{MARKER}"
        try:
            stale = stale or not marker.is_file() or marker.read_text() != digest
        except OSError:
            stale = True
    if not stale:
        return False
    for d in dispatchers:
        d._cache.flush()
    for path in paths:
        try:
            path.mkdir(parents=True, exist_ok=True)
            (path / f"{name}.{MARKER}").write_text(digest)
        except OSError:
            pass
    return True

"""The compiled kernels' cache is flushed when any source they are compiled from changes."""

import types

from tcenv.sim import kernel
from tcenv.sim.compile_cache import MARKER, guard


class _Cache:
    def __init__(self, path):
        self.cache_path = str(path)
        self.flushes = 0

    def flush(self):
        self.flushes += 1


def _module(path, text):
    path.write_text(text)
    m = types.ModuleType(path.stem)
    m.__file__ = str(path)
    return m


def test_guard_flushes_when_a_source_changes(tmp_path):
    cache = _Cache(tmp_path / "cache")
    fn = types.SimpleNamespace(_cache=cache)
    a, b = _module(tmp_path / "a.py", "x = 1\n"), _module(tmp_path / "b.py", "y = 2\n")
    assert guard("k", [fn], [a, b]) and cache.flushes == 1  # no marker yet: whatever is cached is suspect
    assert (tmp_path / "cache" / f"k.{MARKER}").is_file()
    assert not guard("k", [fn], [a, b]) and cache.flushes == 1  # the same sources: the cache stands
    (tmp_path / "b.py").write_text("y = 3\n")  # a dependency changes, the entry points' own file does not
    assert guard("k", [fn], [a, b]) and cache.flushes == 2
    assert not guard("k", [fn], [a, b])


def test_the_kernel_is_guarded_by_every_file_it_is_compiled_from():
    """Every tcenv function the guarded modules use is defined in a guarded module (none was forgotten)."""
    guarded = {m.__name__ for m in kernel._SOURCES}
    for m in kernel._SOURCES:
        for name, value in vars(m).items():
            home = getattr(value, "__module__", None)
            if isinstance(value, types.FunctionType) and home and home.startswith("tcenv.") \
                    and home != "tcenv.sim.compile_cache":
                assert home in guarded, f"{m.__name__}.{name} comes from {home}, which the kernel's cache ignores"

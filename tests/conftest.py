import os
import tempfile

os.environ.setdefault("MPLBACKEND", "Agg")
# the oracle's cache of this test session stays out of the user's ~/.cache/tcenv
os.environ.setdefault("TCENV_CACHE_DIR", tempfile.mkdtemp(prefix="tcenv-test-cache-"))

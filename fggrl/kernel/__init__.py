"""The compiled episode kernel: whole FGGRL episodes over flat arrays (docs/kernel.md).

``fggrl.kernel.run`` is what a study calls. Importing it points numba's on-disk cache at the user's
cache directory (platformdirs) before numba is imported, so compiled code is kept between runs and
never written next to the sources; the first run on a machine says in one line that it compiles.
"""

from fggrl.kernel import cache as _cache

_cache.prepare()  # before any of the compiled modules is imported (each is imported through this package)

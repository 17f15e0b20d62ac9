"""Project-wide test configuration: pytester for the pytest plugin's own tests.

Every edtest module is imported once, up front. An in-process pytester run
(``pytester.runpytest_inprocess``) takes a snapshot of ``sys.modules`` and drops whatever was
first imported inside it; a module with compiled (numba) extensions imported again after that
fails ("duplicate registration"). With everything imported before the first test, and numba's
own typing modules loaded by one compilation (numba imports them at its first compile), nothing
is first imported inside an in-process run, whatever order the tests run in.
"""

import importlib
import pkgutil

import numba

import edtest

pytest_plugins = ["pytester"]

#: Modules that are scripts or entry points, not imported for their definitions.
_SKIP = ("edtest.__main__", "edtest.data.", "edtest.cycles.__main__")

for _info in pkgutil.walk_packages(edtest.__path__, "edtest."):
    if not _info.name.startswith(_SKIP):
        importlib.import_module(_info.name)

numba.njit(lambda x: x + 1.0)(1.0)  # numba loads its typing registry (numba.np.polynomial, …) now

# Extensions that register types once per process and that the report loads lazily (the
# efficiency map's contours: contourpy, "type FillType is already registered" on a re-import)
import contourpy  # noqa: E402,F401
import matplotlib.contour  # noqa: E402,F401
import matplotlib.pyplot  # noqa: E402,F401

# host_env.py - what a host that is not Python needs to load our FMUs
"""Environment for loading the pythonfmu FMUs in a C/C++ host (OSP cosim, fmuCheck, your own).

pythonfmu's binary embeds CPython but does not link libpython, and the
embedded interpreter must find the standard library and an environment with
numpy and scipy.  On Linux:

* ``LD_PRELOAD`` the interpreter's shared libpython;
* ``PYTHONHOME`` = that interpreter's prefix (its standard library);
* ``PYTHONPATH`` = the site-packages holding numpy and scipy.

``auvdock host-env`` prints these for the environment it runs in, as shell
``export`` lines.
"""
import os
import site
import sys
import sysconfig

__all__ = ["python_host_env"]


def python_host_env() -> dict:
    """{variable: value} for a non-Python host to load our FMUs with this Python and its packages.

    Raises
    ------
    RuntimeError
        If this interpreter was built without a shared libpython (then no host can embed it).
    """
    lib = os.path.join(sysconfig.get_config_var("LIBDIR") or "", sysconfig.get_config_var("LDLIBRARY") or "")
    if ".so" not in os.path.basename(lib) or not os.path.exists(lib):
        raise RuntimeError(f"{sys.executable} has no shared libpython ({lib!r}): "
                           "build or install Python with --enable-shared")
    paths = [p for p in site.getsitepackages() if os.path.isdir(p)]
    return {"LD_PRELOAD": lib, "PYTHONHOME": sys.base_prefix, "PYTHONPATH": os.pathsep.join(paths)}

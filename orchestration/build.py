# build.py - package Python slaves as FMUs with pythonfmu
"""Build an FMU from a slave script and the packages it imports.

The packages are copied under their import names into ``resources/``, which
pythonfmu puts first on ``sys.path``; the FMU then needs only the third-party
packages (numpy, scipy) from the interpreter that loads it.  The binary's
exit-time double release is patched out (:mod:`auvdock.host_safety`).
"""
from collections.abc import Sequence
import importlib
from pathlib import Path
import shutil
import tempfile
from typing import Any
import warnings

from pythonfmu import FmuBuilder

from .host_safety import patch_fmu
from .safe_io import PathLike

__all__ = ["package_dir", "build_fmu"]

_IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", "*_fmu.py")


def package_dir(name: str) -> Path:
    """Folder of an importable package (works for regular and editable installs)."""
    module = importlib.import_module(name)
    return Path(module.__file__).parent


def build_fmu(script: PathLike, packages: Sequence[str], dest: PathLike, **options: Any) -> Path:
    """Build one FMU.

    Parameters
    ----------
    script : path-like
        The pythonfmu slave script; its file name must be unique across FMUs
        loaded in one process (pythonfmu issue 228).
    packages : sequence of str
        Import names of the packages the script needs, bundled as resources.
    dest : path-like
        Output folder; the FMU is named after the slave class.
    **options
        pythonfmu model options, e.g. ``canGetAndSetFMUstate=True``.

    Returns
    -------
    pathlib.Path
        The FMU file.
    """
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="auvdock_fmu_") as tmp:
        staging = Path(tmp)
        staged = []
        for pkg in packages:
            target = staging / pkg
            shutil.copytree(package_dir(pkg), target, ignore=_IGNORE)
            staged.append(target)
        script_copy = staging / Path(script).name
        shutil.copy2(script, script_copy)
        fmu = Path(FmuBuilder.build_FMU(script_copy, dest=dest, project_files=staged, **options))
    if not patch_fmu(fmu):
        warnings.warn(f"{fmu}: not pythonfmu 0.7.0's binary; its exit-time double release is not patched "
                      f"(see auvdock.host_safety)", stacklevel=2)
    return fmu

"""Every public function of the packages carries type hints (after python-control's docstrings_test).

A function is public when its name has no leading underscore and it is defined in the module
that holds it (not imported there).  Each of its parameters but ``self`` and ``cls`` has an
annotation, and so has its return; Optional is spelled out where None is allowed, which the
annotations show but this test cannot judge.
"""
import importlib
import inspect
import pkgutil

import pytest

pytestmark = pytest.mark.unit

PACKAGES = ("auvdock", "auvdock_plant", "auvdock_smc", "auvdock_pid", "auvdock_guidance", "auvdock_launcher",
            "auvdock_navigation", "auvdock_fmu_base")


def public_functions():
    """(qualified name, function) of every public module-level function of the packages."""
    out = []
    for package in PACKAGES:
        for info in pkgutil.iter_modules(importlib.import_module(package).__path__, package + "."):
            if info.name.endswith(".__main__"):        # runs the command line when imported
                continue
            module = importlib.import_module(info.name)
            out += [(f"{info.name}.{name}", obj) for name, obj in vars(module).items()
                    if not name.startswith("_") and inspect.isfunction(obj) and obj.__module__ == info.name]
    return out


def unannotated(function):
    """The parameters (and 'return') of ``function`` that carry no annotation."""
    sig = inspect.signature(function)
    missing = [name for name, p in sig.parameters.items()
               if name not in ("self", "cls") and p.annotation is inspect.Parameter.empty]
    return missing + (["return"] if sig.return_annotation is inspect.Signature.empty else [])


def test_the_packages_have_public_functions_to_check():
    # a search that found nothing would pass the test below vacuously
    assert len(public_functions()) > 150


@pytest.mark.parametrize("package", PACKAGES)
def test_every_public_function_is_annotated(package):
    missing = {name: unannotated(f) for name, f in public_functions() if name.startswith(package + ".")}
    assert not {k: v for k, v in missing.items() if v}

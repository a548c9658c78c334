"""What this interpreter can import: versions and files of the packages the backend uses."""

import importlib

PACKAGES = ("numpy", "jax", "jaxlib", "waymax")


def _package(name):
    try:
        module = importlib.import_module(name)
    except Exception as e:  # any import failure is a fact to report, not a crash
        return {"version": None, "file": None, "error": f"{type(e).__name__}: {e}"}
    version = getattr(module, "__version__", None)
    if version is None:
        try:
            from importlib import metadata

            dist = {"waymax": "waymo-waymax"}.get(name, name)
            version = metadata.version(dist)
        except Exception:
            version = "unknown"
    return {"version": str(version), "file": getattr(module, "__file__", None), "error": None}


def describe():
    """Version, file and import error (if any) of each of :data:`PACKAGES`."""
    return {name: _package(name) for name in PACKAGES}


def require_waymax():
    """Imports jax and Waymax, raising ImportError with the reason when either is missing."""
    import jax  # noqa: F401
    import waymax  # noqa: F401
    from waymax import datatypes, dynamics, env  # noqa: F401

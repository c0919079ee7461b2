"""DEM cross-validation workbench: one scenario, several engines, checked against theory.

The Python API (docs/api.md): ``workbench.run(...)``, ``workbench.load(DIR)`` and their
``workbench.Results``, from :mod:`workbench.api`. They are imported on first use, so that
``import workbench`` (which the command line does for every command) stays instant.
"""

__version__ = "0.1.0"

__all__ = ["Results", "__version__", "load", "run"]

_API = ("Results", "load", "run")


def __getattr__(name: str):
    if name in _API:
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_API])

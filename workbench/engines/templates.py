"""The engines' jinja2 templates: package data found through the installed package."""

from __future__ import annotations

import importlib.resources
from pathlib import Path

import jinja2


def template_folder(engine: str):
    """The engine's template folder: the package data ``workbench.templates/<engine>`` of an
    installed workbench, else the repository's ``templates/<engine>`` (a source checkout used
    with PYTHONPATH, where ``workbench.templates`` is not importable)."""
    try:
        folder = importlib.resources.files("workbench.templates") / engine
        if folder.is_dir():
            return folder
    except ModuleNotFoundError:
        pass
    return Path(__file__).resolve().parents[2] / "templates" / engine


def template_environment(engine: str, *, trim_blocks: bool = True) -> jinja2.Environment:
    """A strict jinja2 environment over the engine's templates: an undefined name is an error."""
    folder = template_folder(engine)

    def load(name: str):
        path = folder / name
        if not path.is_file():
            return None
        return path.read_text(encoding="utf-8"), str(path), lambda: True

    return jinja2.Environment(loader=jinja2.FunctionLoader(load),
                              undefined=jinja2.StrictUndefined, autoescape=False,
                              trim_blocks=trim_blocks, lstrip_blocks=trim_blocks,
                              keep_trailing_newline=True)

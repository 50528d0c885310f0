"""A module imported on its first use, so that the command line's parser (which only
names the options) does not import JAX: ``api = deferred("jaxblade.api")`` at the top
of a module, ``api.variance(...)`` in a function body."""

from __future__ import annotations

import importlib


class Deferred:
    """Stands for the module ``name`` and imports it when an attribute is first read."""

    __slots__ = ("_name",)

    def __init__(self, name: str):
        object.__setattr__(self, "_name", name)

    def __getattr__(self, attr: str):
        return getattr(importlib.import_module(self._name), attr)

    def __repr__(self) -> str:
        return f"<deferred module {self._name!r}>"


def deferred(name: str) -> Deferred:
    """The module ``name`` (absolute, e.g. ``"jaxblade.api"``), imported on first attribute access."""
    return Deferred(name)

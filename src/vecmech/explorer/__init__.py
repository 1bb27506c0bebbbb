"""The explorer: the chapter live in a browser (``vecmech serve``).

:mod:`.api` answers the JSON API from plain functions, :mod:`.app` is the web
application (pages, assets, the API's routes, the Host check), :mod:`.server`
runs it on uvicorn; the pages are plain HTML and JavaScript modules in
``static/``, served from the package, nothing from the internet.
"""

from __future__ import annotations

__all__ = ["create_app", "serve", "start"]


def __getattr__(name: str) -> object:
    if name == "create_app":
        from .app import create_app

        return create_app
    if name in ("serve", "start"):
        from . import server

        return getattr(server, name)
    raise AttributeError(name)

"""The REST API (FastAPI): thin routes over :mod:`resetlab.core`."""

from .app import create_app

__all__ = ["create_app"]

"""Replies encoded with orjson: numpy path arrays are written directly, with no
per-cell Python objects, and NaN figures become ``null``."""

from __future__ import annotations

from typing import Any

import orjson
from starlette.responses import Response

__all__ = ["OrjsonResponse", "dumps"]

_OPTIONS = orjson.OPT_SERIALIZE_NUMPY


def dumps(body: Any) -> bytes:
    """``body`` as JSON bytes (numpy arrays and scalars included)."""
    return orjson.dumps(body, option=_OPTIONS)


class OrjsonResponse(Response):
    """A JSON response encoded with :func:`dumps`."""

    media_type = "application/json"

    def render(self, content: Any) -> bytes:
        return dumps(content)

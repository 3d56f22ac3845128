"""Request bodies validated in one pass, for the hot routes.

FastAPI reads a declared body model with ``json.loads`` into Python objects and
then validates those; :func:`read_model` hands the raw bytes to pydantic-core's
JSON validator, which does both at once. Errors are the same
:class:`RequestValidationError` (``loc`` starts with ``"body"``), so they reach the
client as the same 422 ``validation_error`` problem. A route that reads its body
this way declares it with :func:`body_schema`.
"""

from __future__ import annotations

from typing import Any, TypeVar

from fastapi import Request
from fastapi.exceptions import RequestValidationError
from pydantic import BaseModel, ValidationError

__all__ = ["body_schema", "read_model"]

M = TypeVar("M", bound=BaseModel)


async def read_model(request: Request, model: type[M]) -> M:
    """The request's JSON body as ``model`` (:class:`RequestValidationError` if it is not)."""
    try:
        return model.model_validate_json(await request.body())
    except ValidationError as exc:
        errors = exc.errors(include_url=False)
        raise RequestValidationError([{**e, "loc": ("body", *e["loc"])} for e in errors]) from None


def body_schema(model: type[BaseModel]) -> dict[str, Any]:
    """``openapi_extra`` declaring a required JSON body of ``model`` (whose schema the
    document holds because another route takes it as a declared body)."""
    ref = {"$ref": f"#/components/schemas/{model.__name__}"}
    return {"requestBody": {"required": True, "content": {"application/json": {"schema": ref}}}}

"""Touches to the generated OpenAPI document: every error response is
``application/problem+json`` only, FastAPI's default 422 included, and every
operation with a body declares the 400 a body that cannot be read gets."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI

from gridpilot.service.problems import PROBLEM_MEDIA_TYPE

__all__ = ["problem_422s"]

_PROBLEM = {PROBLEM_MEDIA_TYPE: {"schema": {"$ref": "#/components/schemas/Problem"}}}


def problem_422s(app: FastAPI) -> None:
    """Wrap ``app.openapi`` so that error responses declare only problem+json."""
    generate = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is not None:
            return app.openapi_schema
        document = generate()
        for operations in document.get("paths", {}).values():
            for operation in operations.values():
                if "requestBody" in operation:
                    operation["responses"].setdefault(
                        "400", {"description": "The body could not be read (not UTF-8 JSON)."}
                    )
                for status, response in operation.get("responses", {}).items():
                    if status[:1] in ("4", "5"):
                        response["content"] = dict(_PROBLEM)
                        if status == "422":
                            response.setdefault("description", "Validation error")
        schemas = document.get("components", {}).get("schemas", {})
        schemas.pop("HTTPValidationError", None)
        schemas.pop("ValidationError", None)
        app.openapi_schema = document
        return document

    app.openapi = openapi  # type: ignore[method-assign]

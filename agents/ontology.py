"""Typed content: an ontology maps content-type names to pydantic models.

    navigation = Ontology("robotopia.navigation")

    @navigation.content("path-request")
    class PathRequest(BaseModel):
        robot: str
        waypoints: list[tuple[float, float]]

A message built with ``content=PathRequest(...)`` goes out with
``ontology="robotopia.navigation"`` and ``content_type="path-request"``; an
agent that lists ``navigation`` in its ``ontologies`` receives a validated
``PathRequest``, and answers ``not-understood`` to content that does not fit.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from agents.acl import FieldProblem
from agents.keys import NAME_RULE

Model = TypeVar("Model", bound=type[BaseModel])


class ContentError(ValueError):
    """Content that cannot be read: unknown ontology or type, or invalid fields."""

    def __init__(self, reason: str, fields: list[FieldProblem] | None = None):
        super().__init__(reason)
        self.reason = reason
        self.fields = fields or []


class Ontology:
    """A named vocabulary: content-type name -> pydantic model."""

    def __init__(self, name: str):
        self.name = name
        self._models: dict[str, type[BaseModel]] = {}

    def __repr__(self) -> str:
        return f"Ontology({self.name!r}, types={sorted(self._models)})"

    def content(self, content_type: str):
        """Class decorator registering a model under ``content_type``."""

        def register(model: Model) -> Model:
            if content_type in self._models:
                raise ValueError(f"ontology {self.name!r} already has a content type {content_type!r}")
            self._models[content_type] = model
            model.__ontology__ = self.name  # type: ignore[attr-defined]
            model.__content_type__ = content_type  # type: ignore[attr-defined]
            return model

        return register

    @property
    def content_types(self) -> list[str]:
        return sorted(self._models)

    def decode(self, content_type: str | None, content: Any) -> BaseModel:
        """Validate wire content as the model registered under ``content_type``."""
        if content_type is None:
            raise ContentError(
                f"ontology {self.name!r} needs a content_type (one of {self.content_types})"
            )
        model = self._models.get(content_type)
        if model is None:
            raise ContentError(
                f"ontology {self.name!r} has no content type {content_type!r} "
                f"(known: {self.content_types})"
            )
        try:
            return model.model_validate(content)
        except ValidationError as exc:
            raise ContentError(
                f"content is not a valid {self.name}/{content_type}", problems(exc, prefix="content")
            ) from None


def typed_fields(content: Any) -> tuple[str | None, str | None]:
    """(ontology, content_type) of a registered model instance, else (None, None)."""
    cls = type(content)
    return getattr(cls, "__ontology__", None), getattr(cls, "__content_type__", None)


class OntologyRegistry:
    """The ontologies one agent understands, by name."""

    def __init__(self, ontologies: Iterable[Ontology] = ()):
        self._by_name = {o.name: o for o in ontologies}

    def __contains__(self, name: str) -> bool:
        return name in self._by_name

    def add(self, ontology: Ontology) -> None:
        self._by_name[ontology.name] = ontology

    def decode(self, ontology: str, content_type: str | None, content: Any) -> BaseModel:
        known = self._by_name.get(ontology)
        if known is None:
            raise ContentError(f"unknown ontology {ontology!r} (this agent knows: {sorted(self._by_name)})")
        return known.decode(content_type, content)


def problems(exc: ValidationError, prefix: str = "") -> list[FieldProblem]:
    """Pydantic errors as (field path, what was expected) pairs."""
    out = []
    for err in exc.errors(include_url=False):
        path = ".".join(str(p) for p in err["loc"])
        field = f"{prefix}.{path}" if prefix and path else (prefix or path or "<payload>")
        problem = err["msg"]
        if err["type"] == "string_pattern_mismatch" and isinstance(err.get("input"), str):
            problem = f"{err['input']!r} is not usable as an agent name: {NAME_RULE}"
        out.append(FieldProblem(field=field, problem=problem))
    return out

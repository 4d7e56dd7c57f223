"""Typed settings: each stage's config section as frozen dataclasses, built once per job.

The schema (``workflow/schemas/config.schema.yaml``) is the one source of defaults. A stage
declares its section as dataclasses whose fields mirror the schema's keys::

    @section("motion.retarget")
    @dataclass(frozen=True, kw_only=True)
    class RetargetSettings:
        ik_iterations: int = 4
        ...

and builds it from the validated config with :func:`from_config`; library code receives the
dataclass, never the raw dict. The in-code defaults exist so that library users and tests can
write ``RetargetSettings(ik_iterations=2)``; ``tests/test_settings.py`` checks every registered
class against the schema (same keys, same defaults), so the two cannot drift.

Conversions when building: nested dataclass fields are built from their sub-mapping; lists
become tuples (recursively) where the field is a tuple; a key the dataclass does not know is a
:class:`~e2h.config.ConfigError` naming the key.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Callable, Mapping
from functools import cache
from typing import Any, TypeVar

from e2h.config import ConfigError

T = TypeVar("T")

# section path ("motion.retarget") → the dataclass that mirrors it.
REGISTRY: dict[str, type] = {}


def section(path: str) -> Callable[[type[T]], type[T]]:
    """Class decorator: ``cls`` mirrors the config section at ``path`` (dotted)."""

    def register(cls: type[T]) -> type[T]:
        if path in REGISTRY and REGISTRY[path] is not cls:
            raise ValueError(f"two settings classes for config section {path}")
        cls.SECTION = path  # type: ignore[attr-defined]
        REGISTRY[path] = cls
        return cls

    return register


def from_config(cls: type[T], config: Mapping[str, Any]) -> T:
    """``cls`` (a :func:`section`) built from its section of ``config``.

    Raises:
        ConfigError: the section is absent (a job was not given it) or holds an unknown key.
    """
    path = cls.SECTION  # type: ignore[attr-defined]
    node: Any = config
    for part in path.split("."):
        if not isinstance(node, Mapping) or part not in node:
            raise ConfigError(f"config key {path}: missing from this configuration")
        node = node[part]
    return build(cls, node, path)


def build(cls: type[T], values: Mapping[str, Any] | None, path: str) -> T:
    """``cls`` from a mapping (keys absent from it take the dataclass defaults)."""
    values = dict(values or {})
    hints = _hints(cls)
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(values) - names)
    if unknown:
        raise ConfigError(f"config key {path}.{unknown[0]}: unknown key "
                          f"(known keys here: {', '.join(sorted(names))})")
    kwargs = {name: _convert(hints[name], value, f"{path}.{name}")
              for name, value in values.items()}
    try:
        return cls(**kwargs)
    except TypeError as err:  # a required key without a value
        raise ConfigError(f"config key {path}: {err}") from None


def as_dict(settings: Any) -> dict[str, Any]:
    """The settings as plain JSON-able data (tuples → lists), e.g. for MLflow params."""
    return _plain(dataclasses.asdict(settings))


@cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _convert(hint: Any, value: Any, path: str) -> Any:
    for option in _options(hint):
        if dataclasses.is_dataclass(option) and isinstance(value, Mapping):
            return build(option, value, path)
        if typing.get_origin(option) is tuple and isinstance(value, list | tuple):
            args = typing.get_args(option)
            item = args[0] if len(args) == 2 and args[1] is Ellipsis else None
            if item is None:
                return tuple(_convert(a, v, path) for a, v in zip(args, value, strict=False))
            return tuple(_convert(item, v, path) for v in value)
    return value


def _options(hint: Any) -> tuple[Any, ...]:
    """The members of a union hint (``X | None`` → (X, NoneType)), else (hint,)."""
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        return typing.get_args(hint)
    return (hint,)


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value

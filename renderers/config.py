"""Validated knob dataclasses shared by every renderer's configuration.

A renderer's config is a frozen dataclass whose fields are its knobs; field
metadata declares the allowed range or choices::

    cones: int = knob(9, lo=1, hi=64, doc="number of diffuse cones")

``from_mapping`` rejects unknown knobs (with a close-match suggestion),
coerces ``--set key=value`` strings, and checks ranges, naming the knob.
"""
from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from typing import Any, ClassVar

from scenes.errors import ConfigError, suggest

__all__ = ["knob", "KnobConfig", "parse_value"]


def knob(default, *, lo=None, hi=None, choices=None, doc: str = ""):
    """A configuration field with its validation metadata."""
    return field(default=default, metadata={"lo": lo, "hi": hi, "choices": choices, "doc": doc})


def parse_value(text: str):
    """Parse a CLI ``--set`` value: bool, int, float, or string."""
    t = text.strip()
    low = t.lower()
    if low in ("true", "on", "yes"):
        return True
    if low in ("false", "off", "no"):
        return False
    for conv in (int, float):
        try:
            return conv(t)
        except ValueError:
            pass
    return t


@dataclass(frozen=True)
class KnobConfig:
    """Base class: subclass with ``knob`` fields."""

    #: Knobs that choose something arbitrary the image should not depend on (where the samples or voxels
    #: fall): the claims pool a sweep over them (harness/report/pooling.py) and ``lrsm tune`` refuses them.
    PLACEMENT_KNOBS: ClassVar[tuple[str, ...]] = ()

    @classmethod
    def knobs(cls) -> dict[str, dataclasses.Field]:
        return {f.name: f for f in dataclasses.fields(cls)}

    @classmethod
    def from_mapping(cls, values: dict[str, Any] | None = None, *, source: str = "config", strict: bool = False):
        """A validated config from ``values``.  Strings are parsed as the knob's type (command-line ``--set``
        values) unless ``strict`` (a typed file such as TOML: ``cones = "16"`` is then an error, as a quoted
        number is in every other key of a run config)."""
        values = dict(values or {})
        fields = cls.knobs()
        hints = typing.get_type_hints(cls)
        kwargs = {}
        for k, v in values.items():
            if k not in fields:
                raise ConfigError(source, k, f"unknown knob '{k}' for {cls.__name__}{suggest(k, fields)}",
                                  f"known knobs: {', '.join(sorted(fields))}")
            if strict and isinstance(v, str) and hints[k] is not str:
                kind = {bool: "true or false", int: "an integer", float: "a number"}.get(hints[k], "a value")
                raise ConfigError(source, k, f"expected {kind}, got the string {v!r}",
                                  f"write it without quotes: {k} = {v}")
            kwargs[k] = cls._coerce(source, k, v, hints[k], fields[k])
        cfg = cls(**kwargs)
        cfg.validate(source)
        return cfg

    @staticmethod
    def _coerce(source, key, value, typ, f):
        if isinstance(value, str) and typ is not str:
            value = parse_value(value)
        if typ is bool:
            if not isinstance(value, bool):
                raise ConfigError(source, key, f"expected true/false, got {value!r}")
            return value
        if typ is int:
            if isinstance(value, bool) or not (isinstance(value, int) or (isinstance(value, float) and value.is_integer())):
                raise ConfigError(source, key, f"expected an integer, got {value!r}")
            return int(value)
        if typ is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ConfigError(source, key, f"expected a number, got {value!r}")
            if not math.isfinite(float(value)):
                raise ConfigError(source, key, f"expected a finite number, got {value!r}")
            return float(value)
        if typ is str:
            return str(value)
        return value

    def validate(self, source: str = "config") -> None:
        for name, f in self.knobs().items():
            v = getattr(self, name)
            md = f.metadata
            if md.get("choices") is not None and v not in md["choices"]:
                raise ConfigError(source, name, f"value {v!r} is not one of {list(md['choices'])}"
                                  + (suggest(str(v), [str(c) for c in md["choices"]])))
            if md.get("lo") is not None and v < md["lo"]:
                raise ConfigError(source, name, f"value {v!r} is below the minimum {md['lo']}")
            if md.get("hi") is not None and v > md["hi"]:
                raise ConfigError(source, name, f"value {v!r} is above the maximum {md['hi']}")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def replace(self, **changes):
        cfg = dataclasses.replace(self, **changes)
        cfg.validate()
        return cfg

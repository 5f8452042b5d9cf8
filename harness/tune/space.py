"""A technique's tunable knob space and seeded samples of it (random or Sobol).

Each dimension is a knob with either a finite list of values (a knob's declared ``choices``, a bool,
or a list given in the tuning config) or a numeric range ``[lo, hi]`` (the knob's declared
``lo``/``hi`` or a range given in the config); ints are rounded.  A unit-cube point ``u`` maps to
values dimension by dimension: a list takes element ``floor(u * len)``, a range ``lo + u (hi - lo)``.
"""
from __future__ import annotations

import math
import typing
from dataclasses import dataclass

import numpy as np

from scenes.errors import ConfigError

__all__ = ["Dimension", "KnobSpace", "build_space", "METHODS"]

#: Search methods: seeded uniform random points, or a scrambled Sobol sequence (scipy.stats.qmc).
METHODS = ("random", "sobol")


@dataclass(frozen=True)
class Dimension:
    """One knob: ``values`` (a finite list) or ``lo``/``hi`` (a range, ``integer`` rounds)."""

    knob: str
    values: tuple | None = None
    lo: float | None = None
    hi: float | None = None
    integer: bool = False

    def value(self, u: float):
        u = min(max(float(u), 0.0), np.nextafter(1.0, 0.0))
        if self.values is not None:
            return self.values[int(math.floor(u * len(self.values)))]
        v = self.lo + u * (self.hi - self.lo)
        return int(round(v)) if self.integer else float(v)


@dataclass(frozen=True)
class KnobSpace:
    """The dimensions of one technique's search."""

    renderer: str
    dims: tuple[Dimension, ...]

    def size(self) -> int | None:
        """Number of distinct configurations: the product of the dimensions' sizes (a list: its
        length, an integer range: ``hi - lo + 1`` rounded values), ``None`` if any is continuous."""
        total = 1
        for dim in self.dims:
            if dim.values is not None:
                total *= len(set(dim.values))
            elif dim.integer:
                total *= int(round(dim.hi)) - int(round(dim.lo)) + 1
            else:
                return None
        return total

    def sample(self, n: int, *, seed: int, method: str = "sobol", exclude: tuple[dict, ...] = ()) -> list[dict]:
        """Up to ``n`` distinct knob dicts (partial: only the tuned knobs), reproducible from ``seed``.

        The points are the first of the seeded sequence (scrambled Sobol or uniform random) that
        differ from every earlier point and from every dict in ``exclude`` (e.g. the technique's
        default), so no evaluation of an equal budget is spent twice on one configuration (a finite
        space, two values of ``cones``, say, repeats values within a few points).  Fewer than ``n``
        come back only when the space holds fewer distinct configurations (:meth:`size`) outside
        ``exclude``.  Where no point repeats, they are the sequence's first ``n`` points.
        """
        if method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {method!r}")
        d = len(self.dims)
        if n <= 0:
            return []
        taken = {self._key(e) for e in exclude}
        size = self.size()
        want = n if size is None else min(n, size - sum(1 for k in taken if self._inside(k)))
        # draw the sequence in growing prefixes (a prefix of a longer draw is the shorter draw) until
        # `want` distinct points are found; 2^16 points x the space's size bounds the search
        m = max(0, math.ceil(math.log2(n)))
        while True:
            count = 2 ** m
            if method == "sobol":
                from scipy.stats import qmc

                u = qmc.Sobol(d, scramble=True, seed=seed).random_base2(m)
            else:
                u = np.random.default_rng(seed).random((count, d))
            out, seen = [], set(taken)
            for ui in u:
                p = {dim.knob: dim.value(ui[k]) for k, dim in enumerate(self.dims)}
                key = self._key(p)
                if key in seen:
                    continue
                seen.add(key)
                out.append(p)
                if len(out) == want:
                    return out
            if m >= 16 + math.ceil(math.log2(max(n, 1))):
                return out
            m += 2

    def _key(self, point: dict) -> tuple:
        return tuple((dim.knob, point.get(dim.knob)) for dim in self.dims)

    def _inside(self, key: tuple) -> bool:
        """Whether an excluded point (as :meth:`_key`) is one of the space's own configurations."""
        for dim, (_, v) in zip(self.dims, key):
            if dim.values is not None:
                if v not in dim.values:
                    return False
            elif not (isinstance(v, (int, float)) and dim.lo <= v <= dim.hi and (not dim.integer or v == int(v))):
                return False
        return True


def _check_value(cfg_cls, name: str, value, md, source: str, where: str) -> None:
    """``value`` must be one the technique's ``Config`` accepts; the error names the tuning config's key."""
    try:
        cfg_cls.from_mapping({name: value}, source=source)
    except ConfigError as exc:
        if md.get("choices") is not None:
            declared = "from {" + ", ".join(map(str, md["choices"])) + "}"
        elif md.get("lo") is not None and md.get("hi") is not None:
            declared = f"in [{md['lo']}, {md['hi']}]"
        else:
            declared = None
        raise ConfigError(source, where, exc.message,
                          f"give values {declared}, the knob's declared space" if declared else exc.fix) from None


def build_space(renderer: str, spec: dict, *, source: str, key: str) -> KnobSpace:
    """Validate a technique's ``[techniques.<renderer>]`` table into a :class:`KnobSpace`.

    Per knob: ``true`` (its declared choices / bool values / ``lo``..``hi``), a list of values, or
    ``{lo = .., hi = ..}`` inside the declared range.

    Raises
    ------
    ConfigError
        Empty space, unknown knob, a knob without a declared range given as ``true``, values the
        renderer rejects.
    """
    from renderers.registry import renderer_class
    from scenes.errors import suggest

    if renderer == "mitsuba":
        raise ConfigError(source, key, "the Mitsuba reference is what every candidate is scored against, "
                          "not a technique to tune", f"remove [{key}] (its samples are [reference] spp)")
    cfg_cls = renderer_class(renderer, source=source, key=key).Config
    fields = cfg_cls.knobs()
    hints = typing.get_type_hints(cfg_cls)
    if not isinstance(spec, dict) or not spec:
        raise ConfigError(source, key, f"empty knob space for '{renderer}': nothing to tune",
                          "list knobs to tune, e.g. cones = true or start_offset = {lo = 1.0, hi = 4.0}")
    dims = []
    for name, v in spec.items():
        where = f"{key}.{name}"
        if name not in fields:
            raise ConfigError(source, where, f"unknown knob '{name}' for '{renderer}'{suggest(name, fields)}",
                              f"known knobs: {', '.join(sorted(fields))}")
        if name in cfg_cls.PLACEMENT_KNOBS:
            raise ConfigError(source, where, f"'{name}' is a placement knob of '{renderer}' (where its samples or "
                              "voxels happen to fall): tuning it would pick the luckiest placement on the tuning "
                              "scenes", f"remove {name} from the space; sweep it in a run config instead and the "
                              "claims pool the placements (harness/report/pooling.py)")
        md, typ = fields[name].metadata, hints[name]
        integer = typ is int
        if v is True:
            if md.get("choices") is not None:
                dims.append(Dimension(name, values=tuple(md["choices"])))
            elif typ is bool:
                dims.append(Dimension(name, values=(False, True)))
            elif md.get("lo") is not None and md.get("hi") is not None:
                dims.append(Dimension(name, lo=float(md["lo"]), hi=float(md["hi"]), integer=integer))
            else:
                raise ConfigError(source, where, f"knob '{name}' declares no choices or range",
                                  "give a list of values or {lo = .., hi = ..}")
        elif isinstance(v, list):
            if not v:
                raise ConfigError(source, where, "empty list of values", "give at least two values or remove it")
            for x in v:
                _check_value(cfg_cls, name, x, md, source, where)
            dims.append(Dimension(name, values=tuple(v)))
        elif isinstance(v, dict) and set(v) == {"lo", "hi"}:
            lo, hi = v["lo"], v["hi"]
            if not (isinstance(lo, (int, float)) and isinstance(hi, (int, float))) or not lo < hi:
                raise ConfigError(source, where, f"expected numbers lo < hi, got {v!r}")
            for x in (lo, hi):
                _check_value(cfg_cls, name, int(x) if integer else float(x), md, source, where)
            dims.append(Dimension(name, lo=float(lo), hi=float(hi), integer=integer))
        else:
            raise ConfigError(source, where, f"expected true, a list of values or {{lo, hi}}, got {v!r}")
    return KnobSpace(renderer, tuple(dims))

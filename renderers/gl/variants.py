"""Shader permutations: one pass's program compiled per set of knob values folded into constants.

A pass whose per-pixel shader branches on knobs (modes, feature switches) names those uniforms
and their values; :class:`ProgramVariants` compiles the program once per distinct set with the
values as GLSL constants (:func:`renderers.gl.shaders.fold_constants`), so the compiler removes
what the knobs switch off.  This is what a real-time renderer ships (one permutation per feature
set), and the cost of a configuration measured here is then the cost of the work it does: Mesa's
llvmpipe runs both sides of a uniform branch under a lane mask, so an unfolded switched-off
feature still costs its arithmetic there (a GPU skips it).  Images are bit for bit those of the
unfolded program (``tests/test_program_variants.py``).
"""
from __future__ import annotations

from collections import OrderedDict
from contextlib import contextmanager
from typing import Callable

from .lights import set_uniforms

__all__ = ["ProgramVariants", "variant_key", "folding", "folding_enabled"]

_FOLD = [True]


def folding_enabled() -> bool:
    """Whether :class:`ProgramVariants` compiles knob uniforms as constants (default True)."""
    return _FOLD[0]


@contextmanager
def folding(enabled: bool):
    """Within the block, programs are made with (True) or without (False) folded constants.

    Without, the knob values are set as ordinary uniforms: the same image (tested), the cost of an
    uber-shader.  ``bench/constant_folding.py`` measures the difference; renderers keep both kinds
    cached, so switching costs one compile per variant.
    """
    old = _FOLD[0]
    _FOLD[0] = bool(enabled)
    try:
        yield
    finally:
        _FOLD[0] = old


def variant_key(constants: dict) -> tuple:
    """A hashable key of a constants dict (name order does not matter)."""
    return tuple(sorted((str(k), v) for k, v in constants.items()))


class ProgramVariants:
    """Programs of one pass per folded-constant set, least recently used first out.

    Parameters
    ----------
    objects : renderers.gl.objects.GLObjects
        Owner of the programs and vertex arrays ``make`` creates; an evicted variant's are released.
    make : callable
        ``make(objects, constants, defines) -> (program, ...)``: compile the pass with ``constants``
        folded and ``defines`` for the preprocessor, its GL objects owned by ``objects``.
    name : str, keyword-only
        The pass's name in the work counters (its counted variant, ``#define COUNTERS``).
    limit : int, keyword-only
        Variants kept (a sweep over many knob values recompiles the oldest instead of growing).
    """

    def __init__(self, objects, make: Callable[..., tuple], *, name: str = "", limit: int = 16):
        if limit < 1:
            raise ValueError(f"limit must be >= 1, got {limit}")
        self.objects = objects
        self._make = make
        self.name = name
        self.limit = int(limit)
        self._cache: OrderedDict[tuple, tuple] = OrderedDict()
        self.compiled = 0  #: programs compiled so far (a test of the cache reads it)

    def get(self, constants: dict, *, counters=None) -> tuple:
        """What ``make`` returned (the program first) with ``constants`` folded, compiled on first use.

        The values are also set as uniforms on the program: a no-op where they are folded
        (:func:`renderers.gl.lights.set_uniforms` skips names a program lacks), their values where
        folding is off (:func:`folding`).  ``counters`` (a ``WorkCounters``): the counted variant
        instead, always folded (its counts are those of the same work), owned and cached by the
        counters under ``(name, constants)``."""
        if counters is not None:
            return counters.program((self.name, variant_key(constants)),
                                    lambda objs: self._make(objs, dict(constants), {"COUNTERS": 1}))
        fold = folding_enabled()
        key = (fold, variant_key(constants) if fold else ())
        made = self._cache.get(key)
        if made is not None:
            self._cache.move_to_end(key)
        else:
            made = self._make(self.objects, dict(constants) if fold else {}, None)
            self.compiled += 1
            self._cache[key] = made
            while len(self._cache) > self.limit:
                _, old = self._cache.popitem(last=False)
                for obj in reversed(old):
                    self.objects.release(obj)
        set_uniforms(made[0], constants)
        return made

    def __len__(self) -> int:
        return len(self._cache)

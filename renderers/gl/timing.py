"""Per-pass GPU timing behind one small interface.

On Mesa llvmpipe ``GL_TIME_ELAPSED`` queries return nonsense (see
``/work/shared/PLATFORM.md``), so there a pass is timed as ``ctx.finish()`` +
``time.perf_counter()`` around it; on a real GPU GL timer queries are used.
"""
from __future__ import annotations

import contextlib
import time

__all__ = ["PassTimer"]


class PassTimer:
    """Collects milliseconds per named pass.

    Parameters
    ----------
    gl : GLContext
        The context whose work is timed.
    mode : {'auto', 'finish', 'query'}, keyword-only
        ``'auto'`` picks ``'finish'`` on software rasterizers and ``'query'`` on GPUs.

    Examples
    --------
    >>> with timer("shadow"):
    ...     shadow_pass.run(...)
    >>> timer.results()   # {'shadow': 1.7, ...}
    """

    def __init__(self, gl, *, mode: str = "auto"):
        if mode not in ("auto", "finish", "query"):
            raise ValueError(f"PassTimer mode must be auto|finish|query, got {mode!r}")
        self.gl = gl
        self.mode = ("finish" if gl.is_software else "query") if mode == "auto" else mode
        self._ms: dict[str, float] = {}
        self._pending: list[tuple[str, object]] = []

    @contextlib.contextmanager
    def __call__(self, name: str):
        """Time the GL work issued inside the ``with`` block under ``name`` (accumulates on reuse)."""
        ctx = self.gl.ctx
        if self.mode == "query":
            q = ctx.query(time=True)
            with q:
                yield
            self._pending.append((name, q))
        else:
            ctx.finish()
            t0 = time.perf_counter()
            yield
            ctx.finish()
            self._ms[name] = self._ms.get(name, 0.0) + (time.perf_counter() - t0) * 1e3

    def add(self, name: str, ms: float) -> None:
        """Add a CPU-side duration (e.g. readback) in milliseconds."""
        self._ms[name] = self._ms.get(name, 0.0) + float(ms)

    def results(self) -> dict[str, float]:
        """Pass name -> milliseconds (resolves outstanding timer queries)."""
        for name, q in self._pending:
            self._ms[name] = self._ms.get(name, 0.0) + q.elapsed / 1e6
            rel = getattr(q, "release", None) or getattr(getattr(q, "mglo", None), "release", None)
            if rel is not None:
                rel()
        self._pending.clear()
        return dict(self._ms)

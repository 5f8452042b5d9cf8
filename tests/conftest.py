"""Shared pytest fixtures and markers.

* ``@pytest.mark.sponza`` tests are skipped (with the places looked in) when the
  Crytek Sponza asset is not found.
* ``reference_cache``: an empty, per-test reference cache folder; ``$LRSM_CACHE``
  points at its parent so nothing touches ``~/.cache``.
* ``mitsuba_renderer``: one :class:`MitsubaRenderer` for the whole session (it
  caches built Mitsuba scenes, so tests that render the same scene share them).
* ``mitsuba_variant``: the variant ``choose_variant()`` picks on this machine.
"""
from __future__ import annotations

import functools

import pytest

#: Where the Sponza scene file expects its OBJ (relative to the asset search path).
SPONZA_OBJ = "crytek-sponza/sponza.obj"


@functools.lru_cache(maxsize=1)
def sponza_missing_reason() -> str | None:
    """``None`` when the Sponza asset resolves, else the error text naming every place looked in."""
    from scenes.assets import resolve_asset
    from scenes.errors import AssetNotFoundError
    from scenes.loader import DATA_DIR

    try:
        resolve_asset(SPONZA_OBJ, scene_file=DATA_DIR / "sponza.toml", key="shapes[0].file")
    except AssetNotFoundError as exc:
        return str(exc)
    return None


def pytest_collection_modifyitems(config, items):
    reason = sponza_missing_reason()
    if reason is None:
        return
    skip = pytest.mark.skip(reason=f"Sponza asset not available: {reason}")
    for item in items:
        if "sponza" in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def reference_cache(tmp_path, monkeypatch):
    """An empty reference cache folder (``$LRSM_CACHE/references``) private to one test."""
    root = tmp_path / "lrsm-cache"
    monkeypatch.setenv("LRSM_CACHE", str(root))
    return root / "references"


@pytest.fixture(scope="session")
def mitsuba_variant() -> str:
    from renderers.mitsuba.variant import choose_variant

    return choose_variant()[0]


@pytest.fixture(scope="session")
def mitsuba_renderer():
    from renderers.mitsuba.renderer import MitsubaRenderer

    r = MitsubaRenderer()
    yield r
    r.close()

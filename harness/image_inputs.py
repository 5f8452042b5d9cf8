"""Load a user's reference and test images (EXR, PNG or a reference folder) for ``lrsm compare``.

A *reference folder* is what ``lrsm reference --out`` or a run (``<run>/references/<key>/``)
writes: ``<component>.exr`` per component and, for the noise floor, the halves
``half0.<component>.exr`` / ``half1.<component>.exr`` with ``provenance.json`` giving
``spp_halves``.  A single EXR file is one component (``total`` unless told otherwise).

Every problem is an :class:`InputImageError` naming the file and the fix: a missing file,
different sizes, a channel count other than 3 (or 4 with alpha), NaN/Inf, negative radiance
beyond rounding, and an 8-bit PNG given as the linear reference.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from renderers.frame import COMPONENTS, Frame
from scenes.errors import LrsmError

from .metrics import negative_tolerance

__all__ = ["InputImageError", "load_image", "load_pair"]


class InputImageError(LrsmError, ValueError):
    """An input image of ``lrsm compare`` cannot be used."""


def _read(path: Path, *, role: str, allow_png: bool) -> np.ndarray:
    if not path.is_file():
        raise InputImageError(f"{path}: {role} image not found (fix: check the path; a reference folder must "
                              f"hold total.exr)")
    suffix = path.suffix.lower()
    if suffix == ".exr":
        import mitsuba as mi

        from .imageio import _mi

        _mi()
        try:
            a = np.array(mi.Bitmap(str(path)), dtype=np.float32)
        except Exception as exc:  # Mitsuba raises RuntimeError on a truncated or foreign file
            raise InputImageError(f"{path}: cannot read the EXR ({exc}) (fix: re-export it as an RGB "
                                  f"OpenEXR)") from exc
    elif suffix == ".png":
        if not allow_png:
            raise InputImageError(f"{path}: an 8-bit PNG is display-referred (tone-mapped, clipped), not the "
                                  f"linear radiance a {role} must be (fix: pass the EXR, or --png-reference to "
                                  f"decode it with the sRGB curve; relMSE/MARE then measure display values)")
        from PIL import Image

        from scenes.textures import srgb_to_linear

        try:
            with Image.open(path) as im:
                raw = np.asarray(im)
        except Exception as exc:
            raise InputImageError(f"{path}: cannot read the PNG ({exc})") from exc
        if raw.dtype != np.uint8:
            raise InputImageError(f"{path}: PNG of {raw.dtype} samples (fix: save an 8-bit RGB PNG)")
        a = srgb_to_linear(raw.astype(np.float32) / 255.0).astype(np.float32)
    else:
        raise InputImageError(f"{path}: unsupported image type '{suffix}' (fix: pass an .exr or .png file, "
                              f"or a reference folder)")
    if a.ndim == 2:
        a = a[..., None]
    if a.shape[2] == 4:
        a = a[..., :3]
    if a.shape[2] != 3:
        raise InputImageError(f"{path}: {a.shape[2]} channel(s), RGB expected (fix: export RGB or RGBA; for "
                              f"a grey image repeat the channel three times)")
    bad = ~np.isfinite(a)
    if bad.any():
        raise InputImageError(f"{path}: {int(bad.sum())} NaN/Inf value(s), first at pixel (row, col) "
                              f"{tuple(int(v) for v in np.argwhere(bad)[0][:2])} (fix: re-render or clamp them)")
    tol = negative_tolerance(a)
    if (a < -tol).any():
        raise InputImageError(f"{path}: {int((a < -tol).sum())} negative radiance value(s), min {float(a.min()):.4g} "
                              f"(fix: radiance must be >= 0; clamp the image or check how it was computed)")
    return np.maximum(a, 0.0)


def load_image(path: Path | str, *, role: str, component: str = "total", allow_png: bool = True
               ) -> tuple[np.ndarray, Path]:
    """One linear (H, W, 3) float32 image: a file, or ``<component>.exr`` of a folder.

    Returns
    -------
    (image, file) : (numpy.ndarray, Path)
    """
    p = Path(path)
    if p.is_dir():
        p = p / f"{component}.exr"
    return _read(p, role=role, allow_png=allow_png), p


def _spp_halves(folder: Path) -> tuple[float, float] | None:
    prov = folder / "provenance.json"
    if not prov.is_file():
        return None
    try:
        spp = json.loads(prov.read_text(encoding="utf-8")).get("spp_halves")
        return (float(spp[0]), float(spp[1])) if spp else None
    except (ValueError, TypeError, IndexError, KeyError, AttributeError) as exc:
        raise InputImageError(f"{prov}: unreadable spp_halves ({exc}) (fix: re-export the reference with "
                              f"`lrsm reference`)") from exc


def load_pair(reference: Path | str, test: Path | str, *, components=("total",), png_reference: bool = False
              ) -> tuple[Frame, Frame, dict]:
    """The reference and test Frames of ``lrsm compare``, with the reference's halves when present.

    Parameters
    ----------
    reference, test : path
        Files (.exr, .png) or folders holding ``<component>.exr``.
    components : sequence of str
        Components to load (files: exactly one).
    png_reference : bool
        Accept a PNG as the reference (decoded with the sRGB curve).

    Returns
    -------
    (reference, test, info) : (Frame, Frame, dict)
        ``info``: ``files`` (role -> component -> path) and ``halves`` (component -> [paths]).
    """
    comps = tuple(components)
    for c in comps:
        if c not in COMPONENTS:
            raise InputImageError(f"unknown component '{c}' (fix: one of {', '.join(COMPONENTS)})")
    ref_path, tst_path = Path(reference), Path(test)
    if (not ref_path.is_dir() or not tst_path.is_dir()) and len(comps) != 1:
        raise InputImageError(f"{ref_path if not ref_path.is_dir() else tst_path}: a single image is one "
                              f"component (fix: pass --component NAME once, or two folders)")
    ref_imgs, tst_imgs, files, halves, aux_h = {}, {}, {"reference": {}, "test": {}}, {}, {}
    for c in comps:
        r, rp = load_image(ref_path, role="reference", component=c, allow_png=png_reference)
        t, tp = load_image(tst_path, role="test", component=c, allow_png=True)
        if r.shape != t.shape:
            raise InputImageError(f"{tp}: test image is {t.shape[1]}x{t.shape[0]} pixels, the reference {rp} is "
                                  f"{r.shape[1]}x{r.shape[0]} (fix: render both at the same size)")
        ref_imgs[c], tst_imgs[c] = r, t
        files["reference"][c], files["test"][c] = str(rp), str(tp)
        if ref_path.is_dir():
            hp = [ref_path / f"half{h}.{c}.exr" for h in (0, 1)]
            if all(p.is_file() for p in hp):
                ha = _read(hp[0], role="reference half", allow_png=False)
                hb = _read(hp[1], role="reference half", allow_png=False)
                for p, h in zip(hp, (ha, hb)):
                    if h.shape != r.shape:
                        raise InputImageError(f"{p}: reference half is {h.shape[1]}x{h.shape[0]}, the reference "
                                              f"{r.shape[1]}x{r.shape[0]} (fix: use the halves of this reference)")
                aux_h[c] = (ha, hb)
                halves[c] = [str(p) for p in hp]
    aux = {}
    if aux_h:
        aux["halves"] = aux_h
        spp = _spp_halves(ref_path)
        if spp is not None:
            aux["spp_halves"] = spp
    return (Frame(images=ref_imgs, renderer="reference", aux=aux), Frame(images=tst_imgs, renderer="test"),
            {"files": files, "halves": halves})

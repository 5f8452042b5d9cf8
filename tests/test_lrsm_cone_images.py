"""``LRSMRenderer.cone_images`` (the per-cone instrument of bench/per_cone.py): each cone's share of the gather;
the shares add up to the full-resolution gather's indirect light (no blur, no glossy material), with interleaved
cone sampling and solid intervals too."""
from __future__ import annotations

import numpy as np
import pytest

from renderers.registry import create_renderer
from scenes import load_scene


@pytest.mark.parametrize("knobs", [{}, {"interleave": 2, "interleave_filter": False}, {"solid": True},
                                   {"cones": 16, "aperture": 15.0}])
def test_the_cones_shares_add_up_to_the_gather(knobs):
    scene = load_scene("cornell", size=(48, 36))
    with create_renderer("lrsm") as r:
        base = {"gather_scale": 1, "blur": 0, "supersample": 1, "rsm_size": 128}
        full = r.render(scene, config={**base, **{k: v for k, v in knobs.items() if not k.startswith("interleave")}})
        frame, cones = r.cone_images(scene, config={**base, **knobs})
    assert len(cones) == knobs.get("cones", 9)
    total = np.sum(cones, axis=0)
    ref = full.images["indirect"]
    assert ref.max() > 0 and all(c.shape == ref.shape for c in cones)
    assert np.allclose(total, ref, rtol=1e-5, atol=1e-7)
    # every cone adds something somewhere, and no cone is all of it
    shares = [float(c.sum()) / float(ref.sum()) for c in cones]
    assert min(shares) > 0.0 and max(shares) < 0.5


def test_per_cone_bench_prints_one_row_per_cone_and_names_a_missing_shape(capsys):
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    from bench import per_cone

    assert per_cone.main(["--size", "32x32", "--point=-0.9,-1,0.5:0,1,0:white", "--set", "rsm_size=64"]) == 0
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith("| ") and line.split("|")[1].strip().isdigit()]
    assert len(rows) == 9
    exact = [float(v) for v in out.split("exact ", 1)[1].split(";")[0].split()]
    assert exact[0] > exact[1] > 0.0      # beside the red wall the floor's one-bounce light is red
    with pytest.raises(SystemExit):
        per_cone.main(["--without", "no-such-shape"])
    assert "no-such-shape" in capsys.readouterr().err


@pytest.mark.parametrize("knobs", [{}, {"aniso_blend": "spread"}, {"cones": 16, "aperture": 15.0}])
def test_vct_cones_shares_add_up_to_the_full_resolution_trace(knobs):
    """VCTRenderer.cone_images, the twin: the diffuse cones' shares sum to the full-resolution trace (Cornell has
    no glossy material, so there is no specular cone to leave out), whatever the frame's own trace_scale."""
    scene = load_scene("cornell", size=(48, 36))
    with create_renderer("vct") as r:
        full = r.render(scene, config={"trace_scale": 1, "supersample": 1, **knobs})
        frame, cones = r.cone_images(scene, config={"supersample": 1, **knobs})
        half = r.render(scene, config={"supersample": 1, **knobs})
    assert len(cones) == knobs.get("cones", 9)
    ref = full.images["indirect"]
    assert ref.max() > 0 and all(c.shape == ref.shape for c in cones)
    assert np.allclose(np.sum(cones, axis=0), ref, rtol=1e-5, atol=1e-7)
    # the frame itself is the ordinary one (its half-resolution trace), not the re-runs
    assert np.array_equal(frame.images["indirect"], half.images["indirect"])
    shares = [float(c.sum()) / float(ref.sum()) for c in cones]
    assert min(shares) > 0.0 and max(shares) < 0.5

// Interleaved cone sampling (cost knob `interleave`, renderers/lrsm/config.py): in each k x k pixel
// tile every pixel traces the cone along the normal and 1/k^2 of the other cones, cone j >= 1 in the
// pixel of phase (j - 1 + rotation) mod k^2, its weight multiplied by k^2.  Each side cone is traced by
// exactly one pixel of a tile, so the tile average is the full N-cone sum; the rotation (one step per
// tile, along the tile diagonal) keeps neighbouring tiles from repeating one pattern.  The blur that
// follows (lrsm_blur.frag, radius >= k) averages the phases.  u_interleave = 1: every pixel, every cone.
uniform int u_interleave;

// Weight multiplier of cone `cone` at pixel `px`: 0 = not traced here, else 1 (k = 1 or the normal
// cone) or k^2.
float interleaveWeight(int cone, ivec2 px) {
    if (u_interleave <= 1 || cone == 0) return 1.0;
    int k = u_interleave;
    int tiles = k * k;
    ivec2 tile = px / k;
    int phase = (px.x % k) + k * (px.y % k);
    int rot = (tile.x + tile.y) % tiles;
    return ((cone - 1 + rot) % tiles == phase) ? float(tiles) : 0.0;
}

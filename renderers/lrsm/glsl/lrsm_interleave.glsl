// Interleaved cone sampling (cost knob `interleave`, renderers/lrsm/config.py): in each k x k pixel
// tile every pixel traces the cone along the normal and 1/k^2 of the other cones, cone j >= 1 in the
// pixel of phase (j - 1 + rotation) mod k^2, its weight multiplied by k^2.  Each side cone is traced by
// exactly one pixel of a tile, so the tile average is the full N-cone sum; the rotation (one step per
// ROTATION_GROUP^2 tiles along the diagonal) keeps neighbouring tiles from repeating one pattern.  The blur that
// follows (lrsm_blur.frag) averages the phases.  The gather runs on the G-buffer permuted into k x k
// sub-images of u_interleave_block pixels (lrsm_deinterleave.frag): fragment px has phase
// px / block and tile px mod block.  u_interleave = 1: every pixel, every cone.
uniform int u_interleave;
// Tiles (per axis) sharing one rotation: neighbouring fragments of the permuted image are neighbouring
// tiles, so a per-tile rotation would again make every SIMD group run every cone.
const int ROTATION_GROUP = 16;
uniform ivec2 u_interleave_block;

// Weight multiplier of cone `cone` at gather fragment `px`: 0 = not traced here, else 1 (k = 1 or the
// normal cone) or k^2.
float interleaveWeight(int cone, ivec2 px) {
    if (u_interleave <= 1 || cone == 0) return 1.0;
    int k = u_interleave;
    int tiles = k * k;
    ivec2 ph = min(px / u_interleave_block, ivec2(k - 1));
    ivec2 tile = px % u_interleave_block;
    int phase = ph.x + k * ph.y;
    ivec2 group = tile / ROTATION_GROUP;  // one rotation per group of tiles keeps SIMD groups coherent
    int rot = (group.x + group.y) % tiles;
    return ((cone - 1 + rot) % tiles == phase) ? float(tiles) : 0.0;
}

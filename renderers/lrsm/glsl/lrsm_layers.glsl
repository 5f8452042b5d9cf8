// Layer split of the layered RSM: K slabs of linear light depth [b_k, b_{k+1}).
// Filled from renderers/lrsm/layers.py: LayerSplit.uniform_array(MAX_LAYERS) -> u_layer_bounds,
// LayerSplit.count -> u_layer_count.  Twin of layers.py:layer_index (clamped to [0, K-1]).
#define MAX_LAYERS 16

uniform float u_layer_bounds[MAX_LAYERS + 1];
uniform int u_layer_count;

// Slab k of linear light depth z among `count` slabs [b_k, b_{k+1}) (clamped to [0, count - 1]): the layers'
// and the solid pyramid's own (knob solid_slabs, lrsm_cone.glsl).
int slabOf(float z, float bounds[MAX_LAYERS + 1], int count) {
    int k = 0;
    for (int i = 1; i < count; ++i)
        k += (z >= bounds[i]) ? 1 : 0;
    return k;
}

int layerOf(float z) {
    return slabOf(z, u_layer_bounds, u_layer_count);
}

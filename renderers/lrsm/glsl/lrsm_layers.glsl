// Layer split of the layered RSM: K slabs of linear light depth [b_k, b_{k+1}).
// Filled from renderers/lrsm/layers.py: LayerSplit.uniform_array(MAX_LAYERS) -> u_layer_bounds,
// LayerSplit.count -> u_layer_count.  Twin of layers.py:layer_index (clamped to [0, K-1]).
#define MAX_LAYERS 16

uniform float u_layer_bounds[MAX_LAYERS + 1];
uniform int u_layer_count;

int layerOf(float z) {
    int k = 0;
    for (int i = 1; i < u_layer_count; ++i)
        k += (z >= u_layer_bounds[i]) ? 1 : 0;
    return k;
}

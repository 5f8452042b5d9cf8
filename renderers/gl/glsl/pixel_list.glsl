// A list of pixels built on the GPU (renderers/gl/pixel_list.py): a pass appends pixels with
// pixelListAppend, a compute pass then runs one invocation per listed pixel with
// ComputeShader.run_indirect on the same buffer (its first three words are the dispatch's group counts,
// kept equal to ceil(count / PIXEL_LIST_GROUP) by the appends; the Python side resets them to 0, 1, 1).
// pl_items holds at most its length: a consumer reads min(pl_count, pl_items.length()) items.
#define PIXEL_LIST_BINDING 5
#define PIXEL_LIST_GROUP 64   // a consumer's local_size_x
layout(std430, binding = PIXEL_LIST_BINDING) buffer PixelList {
    uint pl_groups_x;
    uint pl_groups_y;
    uint pl_groups_z;
    uint pl_count;
    uint pl_items[];   // x | y << 16
};

void pixelListAppend(ivec2 px) {
    uint i = atomicAdd(pl_count, 1u);
    if (i < uint(pl_items.length())) pl_items[i] = uint(px.x) | (uint(px.y) << 16);
    if (i % uint(PIXEL_LIST_GROUP) == 0u) atomicAdd(pl_groups_x, 1u);
}

ivec2 pixelListItem(uint i) {
    uint v = pl_items[i];
    return ivec2(int(v & 0xffffu), int(v >> 16));
}

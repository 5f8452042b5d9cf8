#version 450 core
// Accumulate the surface area of each voxel and, per ray direction, the area projected along it of
// the surfaces facing that direction (fixed point, atomic):
// opacities and the flux -> radiance normalisation of the resolve pass come from them.
#include "voxel_grid.glsl"
#include "material.glsl"

layout(std430, binding = 0) buffer Voxels { uint vox[]; };

in vec3 g_grid;
in vec2 g_uv;
flat in float g_area_per_frag;
flat in vec3 g_normal;

void main() {
    if (material_cut(g_uv)) discard;
    ivec3 v = ivec3(floor(g_grid));
    if (!voxel_inside(v)) discard;
    int base = VOXEL_UINTS * voxel_index(v);
    float a = g_area_per_frag * AREA_SCALE;
    atomicAdd(vox[base + VOX_AREA], uint(a + 0.5));
    for (int i = 0; i < 3; ++i) {
        uint q = uint(a * abs(g_normal[i]) + 0.5);
        if (q > 0u) atomicAdd(vox[base + VOX_PROJ + facing_slot(i, g_normal[i])], q);
    }
}

#version 450 core
// Light injection: every RSM texel (renderers/rsm/glsl/rsm_map.frag) adds its reflected diffuse
// flux [W] to the voxel holding its world position (fixed point, atomic): in total, and per ray
// direction D along each axis i, weighted by |n_i|, to the one D the surface faces (n.D < 0).
#include "voxel_grid.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(std430, binding = 0) buffer Voxels { uint vox[]; };

uniform sampler2D u_rsm_flux;
uniform sampler2D u_rsm_position;
uniform sampler2D u_rsm_normal;
uniform float u_flux_scale;   // fixed-point units per W

void main() {
    ivec2 t = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = textureSize(u_rsm_flux, 0);
    if (any(greaterThanEqual(t, size))) return;
    vec4 p = texelFetch(u_rsm_position, t, 0);
    if (p.w < 0.5) return;
    vec3 flux = texelFetch(u_rsm_flux, t, 0).rgb;
    if (max(flux.r, max(flux.g, flux.b)) <= 0.0) return;
    ivec3 v = ivec3(floor((u_vox_frame * p.xyz - u_vox_origin) / u_vox_size));
    if (!voxel_inside(v)) return;
    int base = VOXEL_UINTS * voxel_index(v);
    vec3 f = flux * u_flux_scale;
    uvec3 q = uvec3(f + 0.5);
    atomicAdd(vox[base + VOX_FLUX + 0], q.r);
    atomicAdd(vox[base + VOX_FLUX + 1], q.g);
    atomicAdd(vox[base + VOX_FLUX + 2], q.b);
    vec3 n = u_vox_frame * texelFetch(u_rsm_normal, t, 0).xyz;  // along the grid's axes
    for (int i = 0; i < 3; ++i) {
        int slot = facing_slot(i, n[i]);
        uvec3 qd = uvec3(f * abs(n[i]) + 0.5);
        if (qd.r + qd.g + qd.b == 0u) continue;
        int o = base + VOX_DIR_FLUX + 3 * slot;
        atomicAdd(vox[o + 0], qd.r);
        atomicAdd(vox[o + 1], qd.g);
        atomicAdd(vox[o + 2], qd.b);
    }
}

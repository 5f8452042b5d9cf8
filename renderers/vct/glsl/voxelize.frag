#version 450 core
// Accumulate the surface area of each voxel and, per ray direction, the area projected along it of
// the surfaces facing that direction (fixed point, atomic):
// opacities and the flux -> radiance normalisation of the resolve pass come from them.
// Conservative mode (voxelize.geom): a fragment whose centre lies outside the original triangle
// (the half-pixel ring of the over-estimate) adds no area, only the smallest fixed-point unit to
// its voxel's area and facing slots: the voxel is marked occupied without biasing the area sums.
// The same mark goes to every voxel the triangle's plane spans in depth over the pixel.
#include "voxel_grid.glsl"
#include "material.glsl"

layout(std430, binding = 0) buffer Voxels { uint vox[]; };

in vec3 g_grid;
in vec2 g_uv;
flat in float g_area_per_frag;
flat in vec3 g_normal;
flat in vec4 g_aabb;
flat in int g_axis;              // dominant (depth) axis of the projection
flat in vec2 g_tri[3];           // the original triangle in window pixels, counter-clockwise

// Is pixel centre c inside the triangle?  Edge functions with a fill rule for centres on an edge
// (|E| below a rounding tolerance): an edge owns them when its outward normal points to +x (or +y
// when vertical), so a centre on an edge shared by two triangles counts for exactly one of them.
bool inside_triangle(vec2 c) {
    for (int i = 0; i < 3; ++i) {
        vec2 a = g_tri[i], b = g_tri[(i + 1) % 3];
        vec2 e = b - a;
        float f = e.x * (c.y - a.y) - e.y * (c.x - a.x);  // > 0 inside (counter-clockwise)
        float tol = 1e-4 * length(e);
        if (f > tol) continue;
        if (f < -tol) return false;
        vec2 outward = vec2(e.y, -e.x);
        bool owns = outward.x > 0.0 || (outward.x == 0.0 && outward.y > 0.0);
        if (!owns) return false;
    }
    return true;
}

uniform int u_raster_res;
uniform int u_conservative;

void main() {
    bool inside = true;
    if (u_conservative == 1) {
        vec2 ndc = gl_FragCoord.xy / float(u_raster_res) * 2.0 - 1.0;
        if (any(lessThan(ndc, g_aabb.xy)) || any(greaterThan(ndc, g_aabb.zw))) discard;
        inside = inside_triangle(gl_FragCoord.xy);
    }
    if (material_cut(g_uv)) discard;
    ivec3 v = ivec3(floor(g_grid));
    if (u_conservative == 1) {
        // conservative in depth too: mark every voxel the plane spans over this pixel's footprint
        float dz = 0.5 * (abs(dFdx(g_grid[g_axis])) + abs(dFdy(g_grid[g_axis])));
        int z0 = int(floor(g_grid[g_axis] - dz)), z1 = int(floor(g_grid[g_axis] + dz));
        for (int z = z0; z <= min(z1, z0 + 3); ++z) {
            ivec3 m = v;
            m[g_axis] = z;
            if ((inside && z == v[g_axis]) || !voxel_inside(m)) continue;
            int mb = VOXEL_UINTS * voxel_index(m);
            atomicAdd(vox[mb + VOX_AREA], 1u);
            for (int i = 0; i < 3; ++i)
                if (abs(g_normal[i]) > 1e-3) atomicAdd(vox[mb + VOX_PROJ + facing_slot(i, g_normal[i])], 1u);
        }
        if (!inside) return;
    }
    if (!voxel_inside(v)) discard;
    int base = VOXEL_UINTS * voxel_index(v);
    float a = g_area_per_frag * AREA_SCALE;
    atomicAdd(vox[base + VOX_AREA], uint(a + 0.5));
    for (int i = 0; i < 3; ++i) {
        uint q = uint(a * abs(g_normal[i]) + 0.5);
        if (q > 0u) atomicAdd(vox[base + VOX_PROJ + facing_slot(i, g_normal[i])], q);
    }
}

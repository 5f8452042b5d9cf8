#version 450 core
// Voxel SSBO -> level 0 of the voxel textures, premultiplied (radiance * opacity, opacity), stored
// as such (opacity_interp "opacity") or as (radiance * optical depth, optical depth) ("optical_depth",
// voxel_grid.glsl opacity_to_depth):
//   isotropic   a = min(1, A / vs^2)                 L = flux / (pi A)
//   direction D a_D = min(1, P_D / vs^2)             a_D L_D = flux_D / (pi vs^2) * (a_D / (P_D / vs^2))
//     (axis i of D; P_D = sum A |n_i| over surfaces facing the ray: their area projected on the face
//      the ray crosses; flux_D the flux of those surfaces times |n_i|, so a lit Lambertian plane of
//      radiance L gives a_D L_D = a_D L for any orientation; its back side is transparent)
// u_opacity_model == 1 ("occupancy", Crassin et al. 2011 and the public implementations): an
// occupied voxel (any area, conservative marks included) is opaque, a = 1, in the isotropic texture
// and for every ray direction that meets a surface facing it, with that surface's radiance
// L_D = flux_D / (pi vs^2 max(P_D, OCC_MIN_PROJ)); one-sided, a direction with no facing surface (the
// back of a plane, a ray parallel to it) is transparent (tests/test_vct.py), while closed objects
// block from every side through their front faces.  u_opacity_model == 2 ("solid"): such a direction
// sees an opaque black voxel.  OCC_MIN_PROJ bounds the flux / area ratio of voxels
// whose area is a conservative mark or a sliver that the fragment centres barely sampled.
// A voxel that received flux but no rasterised area (a surface exactly on a voxel boundary, so
// voxelization and injection rounded to neighbours) counts as one full face of area, seen only by the
// ray directions its injected texels face.
#include "common.glsl"
#include "voxel_grid.glsl"

layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;
layout(std430, binding = 0) readonly buffer Voxels { uint vox[]; };
layout(rgba16f, binding = 0) writeonly uniform image3D u_iso;
layout(rgba16f, binding = 1) writeonly uniform image3D u_dir0;
layout(rgba16f, binding = 2) writeonly uniform image3D u_dir1;
layout(rgba16f, binding = 3) writeonly uniform image3D u_dir2;
layout(rgba16f, binding = 4) writeonly uniform image3D u_dir3;
layout(rgba16f, binding = 5) writeonly uniform image3D u_dir4;
layout(rgba16f, binding = 6) writeonly uniform image3D u_dir5;
layout(rgba16f, binding = 7) writeonly uniform image3D u_axes;   // rgb: per axis, both signs' stored alpha summed

uniform float u_flux_scale;
uniform int u_opacity_model;   // 0 projected area, 1 occupancy, 2 solid
uniform int u_opacity_interp;  // 0 store (a L, a); 1 store (tau L, tau) (voxel_grid.glsl)

// Smallest projected area (voxel faces) the occupancy model divides flux by: one fragment of
// voxel_supersample 2 on a face-parallel surface.
const float OCC_MIN_PROJ = 0.25;

vec3 flux_at(int o) {
    return vec3(vox[o], vox[o + 1], vox[o + 2]) / u_flux_scale;
}

vec4 directional(int base, int slot, float proj, bool occupied) {
    if (u_opacity_model >= 1) {
        if (!occupied) return vec4(0.0);
        if (proj <= 0.0) return u_opacity_model == 2 ? vec4(0.0, 0.0, 0.0, 1.0) : vec4(0.0);
        vec3 fo = flux_at(base + VOX_DIR_FLUX + 3 * slot);
        return vec4(fo / (PI * u_vox_size * u_vox_size * max(proj, OCC_MIN_PROJ)), 1.0);
    }
    if (proj <= 0.0) return vec4(0.0);
    float a = min(proj, 1.0);
    vec3 f = flux_at(base + VOX_DIR_FLUX + 3 * slot);
    return vec4(f / (PI * u_vox_size * u_vox_size) * (a / proj), a);
}

// premultiplied (a L, a) in the form the textures hold (u_opacity_interp)
vec4 stored(vec4 p) {
    return u_opacity_interp == 1 ? opacity_to_depth(p, TAU_OPAQUE) : p;
}

void main() {
    ivec3 v = ivec3(gl_GlobalInvocationID);
    if (!voxel_inside(v)) return;
    int base = VOXEL_UINTS * voxel_index(v);
    float area = float(vox[base + VOX_AREA]) / AREA_SCALE;  // voxel face areas
    float proj[6];
    for (int k = 0; k < 6; ++k) proj[k] = float(vox[base + VOX_PROJ + k]) / AREA_SCALE;
    vec3 flux = flux_at(base + VOX_FLUX);
    if (area <= 0.0 && max(flux.r, max(flux.g, flux.b)) > 0.0) {
        area = 1.0;
        for (int k = 0; k < 6; ++k) {
            vec3 fk = flux_at(base + VOX_DIR_FLUX + 3 * k);
            proj[k] = max(fk.r, max(fk.g, fk.b)) > 0.0 ? 1.0 : 0.0;  // only the sides that face the light's texels
        }
    }
    vec4 iso = vec4(0.0);
    bool occupied = area > 0.0;
    if (occupied) {
        if (u_opacity_model >= 1) {
            iso = vec4(flux / (PI * max(area, OCC_MIN_PROJ) * u_vox_size * u_vox_size), 1.0);
        } else {
            float a = min(area, 1.0);
            iso = vec4(a * flux / (PI * area * u_vox_size * u_vox_size), a);
        }
    }
    imageStore(u_iso, v, stored(iso));
    vec4 d[6];
    for (int k = 0; k < 6; ++k) d[k] = stored(directional(base, k, proj[k], occupied));
    imageStore(u_dir0, v, d[0]);
    imageStore(u_dir1, v, d[1]);
    imageStore(u_dir2, v, d[2]);
    imageStore(u_dir3, v, d[3]);
    imageStore(u_dir4, v, d[4]);
    imageStore(u_dir5, v, d[5]);
    imageStore(u_axes, v, vec4(d[0].a + d[1].a, d[2].a + d[3].a, d[4].a + d[5].a, 0.0));
}

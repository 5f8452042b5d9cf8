// The dense voxel grid of renderers/vct (see renderers/vct/passes/grid.py).
// World point p lies in voxel floor((p - u_vox_origin) / u_vox_size), 0 <= index < u_vox_res.
// SSBO layout during a frame: VOXEL_UINTS uints per voxel, x-fastest voxel order:
//   [0]      surface area inside the voxel                      (units: voxel face area / AREA_SCALE)
//   [1..6]   projected area for ray direction D = +x, -x, +y, -y, +z, -z: sum of area * |n_axis|
//            over the surfaces that face the ray (n.D < 0)      (same units)
//   [7..9]   injected reflected flux RGB                        (units: 1 / u_flux_scale W)
//   [10..27] directional flux, 6 x RGB: for each D the flux of texels whose surface faces the
//            ray (n.D < 0), times |n_axis|                      (same units)
// Surfaces are one-sided for the cones, like Mitsuba's BSDFs: a ray that meets a surface from its
// back is neither lit nor blocked by it (closed objects still block: their front faces do).
uniform vec3 u_vox_origin;   // world position of the grid's min corner
uniform float u_vox_size;    // world size of one voxel
uniform int u_vox_res;       // voxels per axis

#define VOXEL_UINTS 28
#define VOX_AREA 0
#define VOX_PROJ 1
#define VOX_FLUX 7
#define VOX_DIR_FLUX 10
#define AREA_SCALE 4096.0

int voxel_index(ivec3 v) {
    return (v.z * u_vox_res + v.y) * u_vox_res + v.x;
}

// Slot of the ray direction along axis i that sees a surface with normal component n_i:
// ray +axis (slot 2i) meets surfaces with n_i < 0, ray -axis (slot 2i + 1) those with n_i > 0.
int facing_slot(int i, float n_i) {
    return 2 * i + (n_i > 0.0 ? 1 : 0);
}

bool voxel_inside(ivec3 v) {
    return all(greaterThanEqual(v, ivec3(0))) && all(lessThan(v, ivec3(u_vox_res)));
}

// The dense voxel grid of renderers/vct (see renderers/vct/passes/grid.py).
// World point p lies in voxel floor((u_vox_frame * p - u_vox_origin) / u_vox_size), 0 <= index < u_vox_res.
// SSBO layout during a frame: VOXEL_UINTS uints per voxel, x-fastest voxel order:
//   [0]      surface area inside the voxel                      (units: voxel face area / AREA_SCALE)
//   [1..6]   projected area for ray direction D = +x, -x, +y, -y, +z, -z: sum of area * |n_axis|
//            over the surfaces that face the ray (n.D < 0)      (same units)
//   [7..9]   injected reflected flux RGB                        (units: 1 / u_flux_scale W)
//   [10..27] directional flux, 6 x RGB: for each D the flux of texels whose surface faces the
//            ray (n.D < 0), times |n_axis|                      (same units)
// Surfaces are one-sided for the cones, like Mitsuba's BSDFs: a ray that meets a surface from its
// back is neither lit nor blocked by it (closed objects still block: their front faces do).
uniform mat3 u_vox_frame;    // world -> grid axes (knob grid_axes; identity = the world-aligned grid)
uniform vec3 u_vox_origin;   // position of the grid's min corner, in the grid's frame (u_vox_frame * world)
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

// What the voxel textures hold in alpha (renderers/vct/config.py OPACITY_INTERPS, uniform
// u_opacity_interp): 0 "opacity" a (Crassin et al. 2011: rgb = a L, filtered and interpolated as is),
// 1 "optical_depth" tau = -ln(1 - a) of one texel crossing (rgb = tau L): the quantity that adds up
// along a ray and averages over a mixture (emission-absorption volume rendering), so trilinear
// interpolation between an opaque texel and an empty one keeps the crossing's total opacity.
// An opaque texel (a = 1) holds TAU_OPAQUE: one crossing leaves 1 %, the trace's stop criterion.
// The trace converts interpolated opacities with TAU_SOLID (a = 1 stays opaque over any step).
const float TAU_OPAQUE = 4.60517;   // -ln(0.01)
const float TAU_SOLID = 80.0;

// premultiplied (a L, a) -> (tau L, tau), tau at most tau_max
vec4 opacity_to_depth(vec4 p, float tau_max) {
    if (p.a <= 0.0) return vec4(0.0);
    float tau = -log(max(1.0 - p.a, exp(-tau_max)));
    return vec4(p.rgb * (tau / p.a), tau);
}

// (tau L, tau) -> premultiplied (a L, a)
vec4 depth_to_opacity(vec4 d) {
    if (d.a <= 0.0) return vec4(0.0);
    float a = 1.0 - exp(-d.a);
    return vec4(d.rgb * (a / d.a), a);
}

bool voxel_inside(ivec3 v) {
    return all(greaterThanEqual(v, ivec3(0))) && all(lessThan(v, ivec3(u_vox_res)));
}

#version 450 core
// Anisotropic pre-filtering (Crassin et al. 2011, Sec. 5.1): one mip level of the six directional
// voxel textures from the level below (level 0 is written by resolve.comp).  The value for direction +x of a parent voxel is the average over its 2x2
// cross-section of the front-to-back composite of its two children along +x
// (front = the child a ray travelling +x meets first):
//   c = c_f + (1 - a_f) c_b,   a = a_f + (1 - a_f) a_b        (premultiplied radiance, opacity)
// so a wall perpendicular to the ray stays opaque at every level instead of being averaged with
// the empty space beside it.  Directions: 0 +x, 1 -x, 2 +y, 3 -y, 4 +z, 5 -z.
// With u_opacity_interp == 1 the textures hold (tau L, tau) (voxel_grid.glsl): children are turned
// into (a L, a) for the composite and the average, and the parent back into (tau L, tau).
#include "voxel_grid.glsl"

layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;

uniform int u_opacity_interp;

uniform int u_src_level;    // mip level of the directional textures holding the children
uniform int u_dst_res;      // parent resolution
uniform sampler3D u_src0;
uniform sampler3D u_src1;
uniform sampler3D u_src2;
uniform sampler3D u_src3;
uniform sampler3D u_src4;
uniform sampler3D u_src5;
layout(rgba16f, binding = 0) writeonly uniform image3D u_dst0;
layout(rgba16f, binding = 1) writeonly uniform image3D u_dst1;
layout(rgba16f, binding = 2) writeonly uniform image3D u_dst2;
layout(rgba16f, binding = 3) writeonly uniform image3D u_dst3;
layout(rgba16f, binding = 4) writeonly uniform image3D u_dst4;
layout(rgba16f, binding = 5) writeonly uniform image3D u_dst5;
layout(rgba16f, binding = 6) writeonly uniform image3D u_dst_axes;  // rgb: per axis, both signs' stored alpha summed

vec4 stored_child(int dir, ivec3 p) {
    if (dir == 0) return texelFetch(u_src0, p, u_src_level);
    if (dir == 1) return texelFetch(u_src1, p, u_src_level);
    if (dir == 2) return texelFetch(u_src2, p, u_src_level);
    if (dir == 3) return texelFetch(u_src3, p, u_src_level);
    if (dir == 4) return texelFetch(u_src4, p, u_src_level);
    return texelFetch(u_src5, p, u_src_level);
}

vec4 child(int dir, ivec3 p) {
    vec4 s = stored_child(dir, p);
    return u_opacity_interp == 1 ? depth_to_opacity(s) : s;
}

vec4 composite(vec4 f, vec4 b) {
    return vec4(f.rgb + (1.0 - f.a) * b.rgb, f.a + (1.0 - f.a) * b.a);
}

vec4 directional(int dir, ivec3 base) {
    int ax = dir / 2;
    bool positive = (dir % 2) == 0;
    int a1 = (ax + 1) % 3, a2 = (ax + 2) % 3;
    ivec3 e = ivec3(0);
    e[ax] = 1;
    vec4 sum = vec4(0.0);
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) {
            ivec3 o = ivec3(0);
            o[a1] = i;
            o[a2] = j;
            ivec3 front = base + o + (positive ? ivec3(0) : e);
            ivec3 back = base + o + (positive ? e : ivec3(0));
            sum += composite(child(dir, front), child(dir, back));
        }
    vec4 parent = 0.25 * sum;
    return u_opacity_interp == 1 ? opacity_to_depth(parent, TAU_OPAQUE) : parent;
}

void main() {
    ivec3 v = ivec3(gl_GlobalInvocationID);
    if (any(greaterThanEqual(v, ivec3(u_dst_res)))) return;
    ivec3 base = 2 * v;
    vec4 d[6];
    for (int k = 0; k < 6; ++k) d[k] = directional(k, base);
    imageStore(u_dst0, v, d[0]);
    imageStore(u_dst1, v, d[1]);
    imageStore(u_dst2, v, d[2]);
    imageStore(u_dst3, v, d[3]);
    imageStore(u_dst4, v, d[4]);
    imageStore(u_dst5, v, d[5]);
    imageStore(u_dst_axes, v, vec4(d[0].a + d[1].a, d[2].a + d[3].a, d[4].a + d[5].a, 0.0));
}

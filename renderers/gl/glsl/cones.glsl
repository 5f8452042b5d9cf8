// Diffuse cone set shared by cone-based gathers (VCT, LRSM).
// Filled from renderers/gl/cones.py: ConeSet.uniform_array() -> u_cones,
// ConeSet.n -> u_cone_count, ConeSet.tan_half_angle -> u_cone_tan_half.
// u_cones[k].xyz is the tangent-frame direction (z = normal), .w the cosine
// weight (weights sum to 1: diffuse radiance = albedo * sum_k w_k * L_k).

#define MAX_CONES 16

uniform vec4 u_cones[MAX_CONES];
uniform int u_cone_count;
uniform float u_cone_tan_half;

// Columns tangent, bitangent, normal; twin of cones.py:tangent_frame.
mat3 tangentFrame(vec3 n) {
    vec3 helper = abs(n.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
    vec3 t = normalize(cross(helper, n));
    vec3 b = cross(n, t);
    return mat3(t, b, n);
}

vec3 coneDirection(int k, mat3 frame) {
    return normalize(frame * u_cones[k].xyz);
}

float coneWeight(int k) {
    return u_cones[k].w;
}

// Direction statistics of a cone (unit axis dir, tan of its half-angle), for lookups that weight
// per-axis textures by the cone's own directions instead of its axis's (VCT aniso_blend = "spread",
// LRSM cone_spread).  second_moment[i] = E[w_i^2] over the directions w of the cone's cap,
//   dir_i^2 (1 - s) + (1 - dir_i^2) s / 2,  s = E[sin^2 theta] = (1 - c)(2 + c) / 3  (c = cos half-angle);
// side_share[i] = the share of its directions on dir's side of axis i, 1/2 + |dir_i| / (2 sin half-angle),
// at most 1.  An axis-only weight shows a wide cone only the surfaces facing its axis: an up cone beside
// a wall sees none of it, although half its rays end on the wall (renderers/vct/README.md).
void coneDirectionMoments(vec3 dir, float tan_half, out vec3 second_moment, out vec3 side_share) {
    float cos_half = inversesqrt(1.0 + tan_half * tan_half);
    float spread = (1.0 - cos_half) * (2.0 + cos_half) / 3.0;
    vec3 d2 = dir * dir;
    second_moment = d2 * (1.0 - spread) + (1.0 - d2) * (0.5 * spread);
    side_share = 0.5 + 0.5 * min(abs(dir) / max(tan_half * cos_half, 1e-6), vec3(1.0));
}

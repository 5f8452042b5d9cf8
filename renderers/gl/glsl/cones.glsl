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

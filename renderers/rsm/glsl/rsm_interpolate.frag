#version 450 core
// The paper's screen-space interpolation (Dachsbacher & Stamminger 2005, Sec. 4): the gather runs
// on a low-resolution G-buffer; each full-resolution pixel takes the bilinear blend of the four
// nearest low-resolution results whose surface is similar to its own (normal within
// u_cos_tolerance, position within u_max_dist).  With fewer than 3 similar samples the pixel is
// marked (alpha 0) and gathered at full resolution by rsm_gather.frag.
uniform sampler2D u_g_position;     // full-resolution G-buffer
uniform sampler2D u_g_normal;
uniform sampler2D u_low_position;   // low-resolution G-buffer
uniform sampler2D u_low_normal;
uniform sampler2D u_low_indirect;   // low-resolution gather result
uniform float u_cos_tolerance;
uniform float u_max_dist;           // world units

in vec2 v_uv;
layout(location = 0) out vec4 o_indirect;

// Fewest similar neighbours a pixel may be interpolated from (the paper: 3 of 4).
const int MIN_SIMILAR = 3;

void main() {
    vec4 gp = texture(u_g_position, v_uv);
    if (gp.w < 0.5) { o_indirect = vec4(0.0, 0.0, 0.0, 1.0); return; }
    vec3 n = normalize(texture(u_g_normal, v_uv).xyz);
    ivec2 lsize = textureSize(u_low_indirect, 0);
    vec2 p = v_uv * vec2(lsize) - 0.5;
    ivec2 base = ivec2(floor(p));
    vec2 f = p - vec2(base);
    vec3 sum = vec3(0.0);
    float wsum = 0.0;
    int similar = 0;
    for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 2; ++i) {
            ivec2 t = clamp(base + ivec2(i, j), ivec2(0), lsize - 1);
            vec4 lp = texelFetch(u_low_position, t, 0);
            if (lp.w < 0.5) continue;
            vec3 ln = normalize(texelFetch(u_low_normal, t, 0).xyz);
            if (dot(ln, n) < u_cos_tolerance || distance(lp.xyz, gp.xyz) > u_max_dist) continue;
            float w = (i == 1 ? f.x : 1.0 - f.x) * (j == 1 ? f.y : 1.0 - f.y);
            sum += w * texelFetch(u_low_indirect, t, 0).rgb;
            wsum += w;
            similar += 1;
        }
    if (similar >= MIN_SIMILAR && wsum > 0.0) o_indirect = vec4(sum / wsum, 1.0);
    else o_indirect = vec4(0.0);  // alpha 0: gather this pixel at full resolution
}

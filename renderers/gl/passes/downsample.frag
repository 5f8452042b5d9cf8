#version 450 core
// Box filter: average of the u_factor x u_factor source texels under each destination pixel.
uniform sampler2D u_source;
uniform int u_factor;
layout(location = 0) out vec4 o_color;
void main() {
    ivec2 base = ivec2(gl_FragCoord.xy) * u_factor;
    vec4 s = vec4(0.0);
    for (int y = 0; y < u_factor; ++y)
        for (int x = 0; x < u_factor; ++x)
            s += texelFetch(u_source, base + ivec2(x, y), 0);
    o_color = s / float(u_factor * u_factor);
}

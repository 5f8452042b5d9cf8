// GLSL twin of harness/tonemap.py::tonemap: exposure, clip to [0, 1], sRGB OETF.
vec3 linear_to_srgb(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    vec3 lo = c * 12.92;
    vec3 hi = 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055;
    return mix(hi, lo, lessThanEqual(c, vec3(0.0031308)));
}

vec3 tonemap(vec3 linear_rgb, float exposure) {
    return linear_to_srgb(linear_rgb * exposure);
}

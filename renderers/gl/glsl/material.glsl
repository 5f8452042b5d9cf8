// Per-draw material uniforms, set by renderers.gl.resources.SceneResources.draw().
// A texture REPLACES the constant albedo (Mitsuba diffuse reflectance = bitmap).
// uv: v = 0 is the TOP row of the image, which is texture row 0 (t = 0) as uploaded.
uniform vec3 u_albedo;             // linear RGB, used when there is no texture
uniform sampler2D u_albedo_tex;    // linear RGB(A16F), mipmapped trilinear + anisotropic
uniform bool u_has_albedo_tex;
uniform sampler2D u_alpha_tex;     // R16F alpha (1 = opaque)
uniform bool u_has_alpha_tex;
uniform float u_alpha_cutoff;      // discard where alpha < cutoff
uniform float u_glossy_weight;     // [0, 1]
uniform float u_glossy_alpha;      // GGX roughness (0, 1]
uniform int u_material_id;         // index into Scene.materials

vec3 material_albedo(vec2 uv) {
    return u_has_albedo_tex ? texture(u_albedo_tex, uv).rgb : u_albedo;
}

// True when the fragment is cut out by the alpha mask.
bool material_cut(vec2 uv) {
    return u_has_alpha_tex && texture(u_alpha_tex, uv).r < u_alpha_cutoff;
}

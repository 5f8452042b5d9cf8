// Camera G-buffer access (bind with GBuffer.use(program, first_unit=k), see passes/gbuffer.py).
// Texel row 0 = bottom of the image (GL orientation); fetch with gl_FragCoord-derived ivec2.
uniform sampler2D u_g_position;   // xyz world, w = 1 covered / 0 background
uniform sampler2D u_g_normal;     // unit shading normal, w = material id
uniform sampler2D u_g_albedo;     // linear albedo, w = glossy weight
uniform sampler2D u_g_geometry;   // unit geometric normal, w = GGX alpha

struct GSample {
    bool covered;
    vec3 position;
    vec3 normal;          // shading normal
    vec3 geometric_normal;
    vec3 albedo;
    float glossy_weight;
    float glossy_alpha;
    int material_id;
};

GSample gbuffer_fetch(ivec2 px) {
    vec4 P = texelFetch(u_g_position, px, 0);
    vec4 N = texelFetch(u_g_normal, px, 0);
    vec4 A = texelFetch(u_g_albedo, px, 0);
    vec4 G = texelFetch(u_g_geometry, px, 0);
    GSample s;
    s.covered = P.w > 0.0;
    s.position = P.xyz;
    s.normal = N.xyz;
    s.geometric_normal = G.xyz;
    s.albedo = A.rgb;
    s.glossy_weight = A.w;
    s.glossy_alpha = G.w;
    s.material_id = int(N.w + 0.5);
    return s;
}

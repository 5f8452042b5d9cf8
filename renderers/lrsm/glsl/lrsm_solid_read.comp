#version 450 core
// Read-back of one mip level of the solid pyramid into an SSBO (tests and debug views; moderngl reads
// level 0 of a texture array only).  Layout: [layer][y][x] vec4.
layout(local_size_x = 8, local_size_y = 8) in;
layout(std430, binding = 0) buffer Out { vec4 texels[]; };
uniform sampler2DArray u_solid_map;
uniform int u_level;

void main() {
    ivec3 size = textureSize(u_solid_map, u_level);
    ivec3 t = ivec3(gl_GlobalInvocationID.xy, gl_GlobalInvocationID.z);
    if (t.x >= size.x || t.y >= size.y || t.z >= size.z) return;
    texels[(t.z * size.y + t.y) * size.x + t.x] = texelFetch(u_solid_map, t, u_level);
}

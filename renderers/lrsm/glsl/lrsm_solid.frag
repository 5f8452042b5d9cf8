#version 450 core
// Solid intervals along the light rays (issue 15, knob `solid`): per RSM texel up to two intervals
// [entry, exit]: ENTRY = nearest surface facing the light, EXIT = nearest surface facing away from it
// behind the entry (the far side of a closed object); the second interval starts behind the first exit.
// Inside an interval the light ray runs inside matter, so a cone sample there is blocked even where
// the object's sides are parallel to the light rays and never reach the layered RSM (a wall under an
// overhead light is only its top face in the layers).  One sub-pass per bound (u_pass = 0..3):
//   0: entry 1 = atomicMin over light-facing fragments            -> slots[4 t]
//   1: exit 1  = atomicMin over the others behind entry 1          -> slots[4 t + 1]
//   2: entry 2 = atomicMin over light-facing fragments behind exit 1 -> slots[4 t + 2]
//   3: exit 2  = atomicMin over the others behind entry 2          -> slots[4 t + 3]
#include "common.glsl"
#include "light.glsl"
#include "material.glsl"
#include "lrsm_lightspace.glsl"

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;

layout(std430, binding = 0) buffer SolidSlots { uint slots[]; };

uniform int u_pass;
uniform int u_rsm_size;

void main() {
    if (material_cut(v_uv)) discard;
    precise float z = lightDepth(v_world);
    if (z <= 0.0) discard;
    vec3 ray = (u_rsm_ortho == 1) ? u_light_direction : normalize(v_world - u_light_position);
    bool faces_light = dot(v_normal, ray) < 0.0;
    ivec2 t = ivec2(gl_FragCoord.xy);
    int base = 4 * (t.y * u_rsm_size + t.x);
    uint key = floatBitsToUint(z);           // order-preserving for z > 0
    bool want_front = (u_pass & 1) == 0;
    if (faces_light != want_front) return;
    if (u_pass > 0 && key <= slots[base + u_pass - 1]) return;  // not behind the previous bound
    atomicMin(slots[base + u_pass], key);
}

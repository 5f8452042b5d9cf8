#version 450 core
// Solid intervals along the light rays (issue 15, knob `solid`): per RSM texel up to two intervals
// [entry, exit]: ENTRY = nearest surface facing the light, EXIT = nearest surface facing away from it
// behind the entry (the far side of a closed object), NEXT = nearest light-facing surface behind the
// entry.  The interval is matter only if EXIT < NEXT (an open, one-sided surface such as a floor
// rectangle has a light-facing surface or nothing behind it, never a far side first).  Inside a valid
// interval the light ray runs inside matter, so a cone sample there is blocked even where the object's
// sides are parallel to the light rays and never reach the layered RSM (a wall under an overhead light
// is only its top face in the layers).  Slots per texel (6 t + k), one sub-pass per row:
//   u_pass 0: k = 0 entry 1  = min light-facing depth
//   u_pass 1: k = 1 exit 1   = min far-facing depth > entry 1;   k = 2 next 1 = min light-facing > entry 1
//   u_pass 2: k = 3 entry 2  = next 1, stored;  k = 4 exit 2 = min far-facing depth > entry 2;
//             k = 5 next 2 = min light-facing > entry 2
// Entry 2 is the nearest light-facing depth behind interval 1 (behind exit 1 if interval 1 is matter,
// else behind entry 1), and that is next 1 in both cases: no light-facing depth lies in (entry 1, next 1),
// and exit 1 < next 1 when interval 1 is matter.  So three draws serve (a fourth computed entry 2 again).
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
    int base = 6 * (t.y * u_rsm_size + t.x);
    uint key = floatBitsToUint(z);           // order-preserving for z > 0
    if (u_pass == 0) {
        if (faces_light) atomicMin(slots[base], key);
    } else if (u_pass == 1) {
        uint entry = slots[base];
        if (key > entry) atomicMin(slots[base + 1 + (faces_light ? 1 : 0)], key);
    } else {
        uint entry = slots[base + 2];
        slots[base + 3] = entry;  // every fragment of the texel stores the same value (a texel with none has next 1 empty)
        if (key > entry) atomicMin(slots[base + 4 + (faces_light ? 1 : 0)], key);
    }
}

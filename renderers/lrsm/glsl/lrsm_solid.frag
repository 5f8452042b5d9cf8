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
//   u_pass 2: k = 3 entry 2  = min light-facing depth > start 2 (exit 1 if interval 1 is matter, else entry 1)
//   u_pass 3: k = 4 exit 2   = min far-facing depth > entry 2;   k = 5 next 2 = min light-facing > entry 2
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

const uint EMPTY_SLOT = 0xFFFFFFFFu;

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
    } else if (u_pass == 1 || u_pass == 3) {
        uint entry = slots[base + (u_pass == 1 ? 0 : 3)];
        if (key > entry) atomicMin(slots[base + (u_pass == 1 ? 1 : 4) + (faces_light ? 1 : 0)], key);
    } else {
        uint x1 = slots[base + 1], n1 = slots[base + 2];
        uint start = (x1 != EMPTY_SLOT && x1 < n1) ? x1 : slots[base];
        if (faces_light && key > start) atomicMin(slots[base + 3], key);
    }
}

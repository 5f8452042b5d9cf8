#version 450 core
// Solid intervals along the light rays (issue 15, knob `solid`): per RSM texel up to two intervals
// [entry, exit]: ENTRY = nearest surface facing the light, EXIT = nearest surface facing away from it
// behind the entry (the far side of a closed object), NEXT = nearest light-facing surface behind the
// entry.  The interval is matter only if EXIT < NEXT (an open, one-sided surface such as a floor
// rectangle has a light-facing surface or nothing behind it, never a far side first).  Inside a valid
// interval the light ray runs inside matter, so a cone sample there is blocked even where the object's
// sides are parallel to the light rays and never reach the layered RSM (a wall under an overhead light
// is only its top face in the layers).  The slots and their rows: lrsm_solid_slots.glsl.  Rows 0 and 1
// are filled by the layered-RSM pass's two draws (lrsm_rsm.frag), so this program draws row 2 only.
// Entry 2 is the nearest light-facing depth behind interval 1 (behind exit 1 if interval 1 is matter,
// else behind entry 1), and that is next 1 in both cases: no light-facing depth lies in (entry 1, next 1),
// and exit 1 < next 1 when interval 1 is matter.  So one draw serves here (four did, then three).
#include "common.glsl"
#include "light.glsl"
#include "material.glsl"
#include "lrsm_lightspace.glsl"
#include "lrsm_solid_slots.glsl"

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;

uniform int u_rsm_size;

void main() {
    if (material_cut(v_uv)) discard;
    precise float z = lightDepth(v_world);
    vec3 ray = (u_rsm_ortho == 1) ? u_light_direction : normalize(v_world - u_light_position);
    ivec2 t = ivec2(gl_FragCoord.xy);
    solidSlotsRow(2, t.y * u_rsm_size + t.x, z, v_normal, ray);
}

// Solid-interval slots (issue 15, knob `solid`; passes/solid.py): per RSM texel t six uints at 6 t + k,
// the order-preserving bits of linear light depths (float bits of z > 0), EMPTY = 0xFFFFFFFF:
//   k = 0 entry 1 = min light-facing depth
//   k = 1 exit 1  = min far-facing depth > entry 1;   k = 2 next 1 = min light-facing depth > entry 1
//   k = 3 entry 2 = next 1, stored;  k = 4 exit 2 = min far-facing depth > entry 2;
//   k = 5 next 2  = min light-facing > entry 2
// Row `row` of a fragment at texel `texel` with linear light depth z and (unnormalised) normal n.  Rows 0
// and 1 are filled by the layered-RSM sub-passes (lrsm_rsm.frag: its depth and attribute draws, which see
// exactly these fragments), row 2 by lrsm_solid.frag: one extra scene draw instead of three.
layout(std430, binding = 3) buffer SolidSlots { uint solid_slots[]; };

void solidSlotsRow(int row, int texel, float z, vec3 n, vec3 ray) {
    if (z <= 0.0) return;
    bool faces_light = dot(n, ray) < 0.0;
    int base = 6 * texel;
    uint key = floatBitsToUint(z);           // order-preserving for z > 0
    if (row == 0) {
        if (faces_light) atomicMin(solid_slots[base], key);
    } else if (row == 1) {
        uint entry = solid_slots[base];
        if (key > entry) atomicMin(solid_slots[base + 1 + (faces_light ? 1 : 0)], key);
    } else {
        uint entry = solid_slots[base + 2];
        solid_slots[base + 3] = entry;  // every fragment of the texel stores the same value (a texel with none has next 1 empty)
        if (key > entry) atomicMin(solid_slots[base + 4 + (faces_light ? 1 : 0)], key);
    }
}

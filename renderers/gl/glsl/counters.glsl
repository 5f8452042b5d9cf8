// Hardware-independent work counters (renderers/gl/counters.py), compiled only with -DCOUNTERS.
// Without COUNTERS every macro expands to nothing: the timed shaders are the uncounted ones.
// A fragment counts into a private array (no contention while it runs) and adds it to the
// shared SSBO once, in COUNTERS_FLUSH(), as 64-bit sums (lo word + carry into the hi word).
// Slots (mirrored by SLOT_* in counters.py): 0 fragments, 1 cone samples, 2 G-buffer lookups,
// 3..6 the pass's own texture classes (named per pass in Python), 7 pass-specific event.
#ifdef COUNTERS
#define WC_SLOTS 8
layout(std430, binding = 7) buffer WorkCounters { uint wc_raw[]; };
uint wc_local[WC_SLOTS];
#define COUNTERS_BEGIN() { for (int wc_i = 0; wc_i < WC_SLOTS; ++wc_i) wc_local[wc_i] = 0u; wc_local[0] = 1u; }
#define WC_ADD(slot, n) { wc_local[slot] += uint(n); }
void wc_flush() {
    for (int i = 0; i < WC_SLOTS; ++i) {
        uint v = wc_local[i];
        if (v == 0u) continue;
        uint old = atomicAdd(wc_raw[2 * i], v);
        if (old + v < old) atomicAdd(wc_raw[2 * i + 1], 1u);
    }
}
#define COUNTERS_FLUSH() wc_flush()
#else
#define COUNTERS_BEGIN()
#define WC_ADD(slot, n)
#define COUNTERS_FLUSH()
#endif
#define COUNT_SAMPLE() WC_ADD(1, 1)
#define COUNT_GBUFFER(n) WC_ADD(2, n)
#define COUNT_FETCH(slot, n) WC_ADD(slot, n)

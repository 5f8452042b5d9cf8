// Mitsuba 3 `spot` emitter falloff (src/emitters/spot.cpp, falloff_curve):
//   f = 1                                        for theta <= beam_width
//   f = (cutoff - theta) / (cutoff - beam_width) for beam_width < theta < cutoff
//   f = 0                                        for theta >= cutoff
// Mitsuba tests cos_theta >= cos(beam) for the plateau and cos_theta > cos(cutoff) for the cone.
// Radiance-like quantity arriving at distance d: intensity * f / d^2.
// Twin: tests/oracle.py::spot_falloff.
#include "common.glsl"

// cos_theta: cosine between the spot axis and the direction light -> point.
// Angles in radians.
float spot_falloff(float cos_theta, float cutoff, float beam_width) {
    float cos_cutoff = cos(cutoff);
    float cos_beam = cos(beam_width);
    if (!(cos_theta > cos_cutoff)) return 0.0;
    if (cos_theta >= cos_beam) return 1.0;
    float inv_transition = 1.0 / (cutoff - beam_width);
    return (cutoff - acos(clamp(cos_theta, -1.0, 1.0))) * inv_transition;
}

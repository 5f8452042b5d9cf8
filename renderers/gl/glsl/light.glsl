// The scene's one light (spot or directional), as Mitsuba's `spot` / `directional` emitters.
// Set the uniforms with renderers.gl.lights.set_light_uniforms(program, light).
// Twin: tests/oracle.py::light_incident.
#include "common.glsl"
#include "spot.glsl"

#define LIGHT_SPOT 0
#define LIGHT_DIRECTIONAL 1

uniform int u_light_type;          // LIGHT_SPOT or LIGHT_DIRECTIONAL
uniform vec3 u_light_position;     // spot: world position
uniform vec3 u_light_direction;    // unit; spot: axis, directional: direction light travels
uniform vec3 u_light_intensity;    // spot: W/sr; directional: irradiance W/m^2
uniform float u_light_cutoff;      // spot: cutoff half-angle, radians
uniform float u_light_beam;        // spot: beam-width half-angle, radians

// Radiance-like incident term at world point p: spot I*f/d^2, directional E.
// Returns the unit direction towards the light in `to_light` and the distance in `dist`
// (a huge value for directional light).
vec3 light_incident(vec3 p, out vec3 to_light, out float dist) {
    if (u_light_type == LIGHT_DIRECTIONAL) {
        to_light = -u_light_direction;
        dist = 3.0e38;
        return u_light_intensity;
    }
    vec3 d = p - u_light_position;
    float d2 = dot(d, d);
    dist = sqrt(d2);
    vec3 dir = d / dist;
    to_light = -dir;
    float f = spot_falloff(dot(dir, u_light_direction), u_light_cutoff, u_light_beam);
    return u_light_intensity * (f / d2);
}

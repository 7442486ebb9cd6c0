// Compute splats (render/renderer.cpp, Renderer::drawSplats): the fluid's sphere impostors
// rasterised by one thread a particle instead of the GL's rasteriser (docs/rendering.md, "Compute
// splats"). Each thread visits the pixel centres of its sprite square (sphere.glsl) and intersects
// their eye rays with its sphere, as a point sprite's fragments do. Integer atomics only, so the
// result does not depend on the order the threads run in:
//   pass 0: per pixel the smallest window depth (its float bits: non-negative floats order as uints);
//   pass 1: per pixel the smallest index among the particles at that depth (splat_resolve.frag
//           shades it);
//   pass 2: per pixel the chords through every sphere and the chords times the field, summed in
//           fixed point (uThicknessUnit metres a count).
layout(local_size_x = 128) in;

layout(std430, binding = 0) readonly buffer Particles { vec4 particle[]; };  // xyz, colour scalar
layout(std430, binding = 1) readonly buffer Densities { float density[]; };  // rho / rho0
layout(std430, binding = 2) buffer Nearest { uint nearest[]; };
layout(std430, binding = 3) buffer Winner { uint winner[]; };
layout(std430, binding = 4) buffer Thickness { uint thickness[]; };  // two a pixel

uniform mat4 uView, uProj;
uniform float uRadius;
uniform vec2 uViewport;  // pixels
uniform vec2 uRange;     // colour scalar at 0 and 1 of the map
uniform uint uCount;
uniform int uPass;
uniform int uSpray;  // impostor.vert's: 0 every particle, 1 all but the spray, 2 the spray only
uniform float uSprayBelow;
uniform float uThicknessUnit;

#include "sphere.glsl"

void splat(uint i) {
    vec4 q = particle[i];
    if (uSpray != 0 && (density[i] < uSprayBelow) == (uSpray == 1)) return;
    vec3 c = (uView * vec4(q.xyz, 1.0)).xyz;
    if (length(c) <= uRadius * 1.001) return;
    vec2 lo, hi;
    spriteSquare(c, uRadius, uProj, uViewport, lo, hi);
    // The pixels whose centres lie in [lo - 0.5, hi + 0.5] (a sprite's rim pixels too).
    ivec2 size = ivec2(uViewport);
    ivec2 p0 = max(ivec2(floor(lo)), ivec2(0)), p1 = min(ivec2(floor(hi)), size - 1);
    float field = mappedField(q.w, uRange);
    for (int y = p0.y; y <= p1.y; ++y)
        for (int x = p0.x; x <= p1.x; ++x) {
            vec3 d = pixelRay(vec2(x, y) + 0.5, uViewport, uProj);
            float disc = rayDisc(d, c, uRadius);
            if (disc < 0.0) continue;
            uint pixel = uint(y * size.x + x);
            if (uPass == 2) {
                uint chord = uint(2.0 * sqrt(disc) / uThicknessUnit + 0.5);
                atomicAdd(thickness[2u * pixel], chord);
                atomicAdd(thickness[2u * pixel + 1u], uint(float(chord) * field + 0.5));
                continue;
            }
            float depth = windowDepth((dot(d, c) - sqrt(disc)) * d, uProj);
            if (depth >= 1.0) continue;  // beyond the far plane, as the depth test against 1 drops it
            uint key = floatBitsToUint(depth);
            if (uPass == 0)
                atomicMin(nearest[pixel], key);
            else if (nearest[pixel] == key)
                atomicMin(winner[pixel], i);
        }
}

void main() {
    uint stride = gl_NumWorkGroups.x * gl_WorkGroupSize.x;
    for (uint i = gl_GlobalInvocationID.x; i < uCount; i += stride) splat(i);
}

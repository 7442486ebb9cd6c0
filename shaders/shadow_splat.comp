// Compute splats of the shadow map's fluid casters (render/renderer.cpp, renderShadowMap): what
// shadow_sphere.vert/.frag rasterise, a thread a particle instead. Per texel of the map, the
// smallest window depth (its float bits: non-negative floats order as uints) of the spheres'
// surfaces nearest the light, orthographic along it (light-space z grows towards the light).
layout(local_size_x = 128) in;

layout(std430, binding = 0) readonly buffer Particles { vec4 particle[]; };
layout(std430, binding = 2) buffer Nearest { uint nearest[]; };

uniform mat4 uLightView, uLightProj;
uniform float uRadius;
uniform int uSize;  // texels a side
uniform uint uCount;

void splat(uint i) {
    vec3 c = (uLightView * vec4(particle[i].xyz, 1.0)).xyz;
    // The caster's square c.xy +- r in texel coordinates (an orthographic map: an axis-aligned
    // box), and the texel centres in it.
    vec2 centre = ((uLightProj * vec4(c, 1.0)).xy * 0.5 + 0.5) * float(uSize);
    vec2 extent = uRadius * vec2(uLightProj[0][0], uLightProj[1][1]) * 0.5 * float(uSize);
    ivec2 p0 = max(ivec2(floor(centre - extent)), ivec2(0)), p1 = min(ivec2(floor(centre + extent)), ivec2(uSize - 1));
    for (int y = p0.y; y <= p1.y; ++y)
        for (int x = p0.x; x <= p1.x; ++x) {
            vec2 uv = (vec2(x, y) + 0.5 - centre) / extent;  // shadow_sphere.frag's vUv
            float q = dot(uv, uv);
            if (q > 1.0) continue;
            vec4 clip = uLightProj * vec4(0.0, 0.0, c.z + uRadius * sqrt(1.0 - q), 1.0);
            float depth = clamp(clip.z / clip.w * 0.5 + 0.5, 0.0, 1.0);
            if (depth >= 1.0) continue;
            atomicMin(nearest[uint(y * uSize + x)], floatBitsToUint(depth));
        }
}

void main() {
    uint stride = gl_NumWorkGroups.x * gl_WorkGroupSize.x;
    for (uint i = gl_GlobalInvocationID.x; i < uCount; i += stride) splat(i);
}

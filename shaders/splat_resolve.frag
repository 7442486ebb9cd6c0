// Compute splats, the last pass (splat.comp): per pixel the particle that won it, shaded and its
// depth written exactly as impostor.frag does for a point sprite; or the summed thickness.
uniform mat4 uView, uProj;
uniform float uRadius;
uniform float uAmbient;
uniform vec3 uLight;  // unit, view space, towards the key light
uniform vec2 uViewport;
uniform vec2 uRange;
uniform int uUniformColor;
uniform vec3 uColor;
uniform int uOutput;  // impostor.frag's: 0 shaded colour, 1 eye distance along -z, 2 thickness
uniform float uThicknessUnit;

layout(std430, binding = 0) readonly buffer Particles { vec4 particle[]; };
layout(std430, binding = 3) readonly buffer Winner { uint winner[]; };
layout(std430, binding = 4) readonly buffer Thickness { uint thickness[]; };

#include "sphere.glsl"

layout(location = 0) out vec4 outColor;

void main() {
    uint pixel = uint(gl_FragCoord.y) * uint(uViewport.x) + uint(gl_FragCoord.x);
    if (uOutput == 2) {
        outColor = vec4(vec2(thickness[2u * pixel], thickness[2u * pixel + 1u]) * uThicknessUnit, 0.0, 1.0);
        return;
    }
    uint i = winner[pixel];
    if (i == 0xffffffffu) discard;
    vec4 q = particle[i];
    vec3 c = (uView * vec4(q.xyz, 1.0)).xyz;
    vec3 d = pixelRay(gl_FragCoord.xy, uViewport, uProj);
    vec3 p = (dot(d, c) - sqrt(max(rayDisc(d, c, uRadius), 0.0))) * d;
    gl_FragDepth = windowDepth(p, uProj);
    if (uOutput == 1) {
        outColor = vec4(-p.z, 0.0, 0.0, 1.0);
        return;
    }
    vec3 color = uUniformColor == 1 ? uColor : colormap(mappedField(q.w, uRange));
    outColor = vec4(shadeSphere(p, (p - c) / uRadius, d, color, uLight, uAmbient), 1.0);
}

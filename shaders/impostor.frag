// Ray-sphere intersection per fragment (sphere.glsl): exact silhouette, normal and depth.
// gl_FragDepth is the projected depth of that point, never nearer than the quad (depth_greater:
// early depth rejection stays on).
uniform mat4 uProj;
uniform float uRadius;
uniform float uAmbient;
uniform vec3 uLight;  // unit, view space, towards the key light
uniform int uPoints;     // 1: a point sprite: the ray through the pixel centre (impostor.vert)
uniform vec2 uViewport;  // pixels
uniform int uOutput;  // 0 shaded colour; surface mode: 1 eye distance along -z, 2 thickness and
                      // the chord-weighted field (additive)

#include "sphere.glsl"

in vec3 vViewPos;
flat in vec3 vCentre;
flat in vec3 vColor;
flat in float vField;

layout(depth_greater) out float gl_FragDepth;
layout(location = 0) out vec4 outColor;

void main() {
    vec3 d = uPoints == 1 ? pixelRay(gl_FragCoord.xy, uViewport, uProj) : normalize(vViewPos);
    float disc = rayDisc(d, vCentre, uRadius);
    if (disc < 0.0) discard;
    vec3 p = (dot(d, vCentre) - sqrt(disc)) * d;
    gl_FragDepth = windowDepth(p, uProj);
    if (uOutput == 1) {
        outColor = vec4(-p.z, 0.0, 0.0, 1.0);
        return;
    }
    if (uOutput == 2) {
        float chord = 2.0 * sqrt(disc);  // through the sphere
        outColor = vec4(chord, chord * vField, 0.0, 1.0);
        return;
    }
    outColor = vec4(shadeSphere(p, (p - vCentre) / uRadius, d, vColor, uLight, uAmbient), 1.0);
}

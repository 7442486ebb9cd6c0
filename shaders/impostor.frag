// Ray-sphere intersection per fragment: exact silhouette, normal and depth. The eye ray through the
// fragment, t d with |d| = 1, meets |t d - C| = r at t = d.C - sqrt((d.C)^2 - |C|^2 + r^2).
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

in vec3 vViewPos;
flat in vec3 vCentre;
flat in vec3 vColor;
flat in float vField;

layout(depth_greater) out float gl_FragDepth;
layout(location = 0) out vec4 outColor;

void main() {
    vec3 d = normalize(vViewPos);
    if (uPoints == 1) {
        vec2 ndc = gl_FragCoord.xy / uViewport * 2.0 - 1.0;
        d = normalize(vec3(ndc.x / uProj[0][0], ndc.y / uProj[1][1], -1.0));
    }
    float b = dot(d, vCentre);
    float disc = b * b - dot(vCentre, vCentre) + uRadius * uRadius;
    if (disc < 0.0) discard;
    float t = b - sqrt(disc);
    vec3 p = t * d;
    vec3 n = (p - vCentre) / uRadius;
    vec4 clip = uProj * vec4(p, 1.0);
    gl_FragDepth = clamp(clip.z / clip.w * 0.5 + 0.5, 0.0, 1.0);
    if (uOutput == 1) {
        outColor = vec4(-p.z, 0.0, 0.0, 1.0);
        return;
    }
    if (uOutput == 2) {
        float chord = 2.0 * sqrt(disc);  // through the sphere
        outColor = vec4(chord, chord * vField, 0.0, 1.0);
        return;
    }
    // Blinn-Phong with the key light (by default from the upper left behind the eye).
    vec3 l = uLight;
    vec3 h = normalize(l - d);
    float shadow = shadowAt(p, n);
    float diffuse = max(dot(n, l), 0.0) * shadow;
    float specular = pow(max(dot(n, h), 0.0), 48.0) * 0.35 * shadow;
    outColor = vec4(vColor * (uAmbient + (1.0 - uAmbient) * diffuse) + vec3(specular), 1.0);
}

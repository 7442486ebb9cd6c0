// Screen-space fluid surface, step 3: shade the smoothed depth as a water surface. Normals from
// the reconstructed eye positions (the smaller one-sided difference, so edges do not bleed);
// refraction of the scene behind (offset by the normal, more through thicker fluid); Beer-Lambert
// absorption exp(-k T) over the thickness T; Schlick's Fresnel reflection (Schlick 1994, F0 = 0.02
// for water) of an environment fixed in the world: render.environment's equirectangular image, or
// a sky (the scene's background below the horizon, a gradient to the zenith above it); a specular
// highlight. Writes the surface's depth. With a field, the water scatters the colour map of the chord-weighted mean field along the pixel's ray.
uniform sampler2D uDepth;      // smoothed eye depth, 0 = no fluid
uniform sampler2D uThickness;  // r: summed chord lengths [m]; g: summed chord x field in [0, 1]
uniform sampler2D uScene;      // the scene without the fluid
uniform mat4 uProj;
uniform vec3 uAbsorption;      // [1/m] per channel
uniform vec3 uWaterColor;      // scattered by thick water
uniform int uField;            // 1: uWaterColor is the field's colour map instead
uniform float uRefraction;     // screen offset per metre of thickness
uniform vec3 uLight;           // unit, view space, towards the key light
uniform mat3 uViewToWorld;     // the view's rotation, inverted (world z is up)
uniform vec3 uBackground;      // the scene's background: the environment below the horizon
uniform int uEnvironmentOn;    // 1: reflect uEnvironment instead of the gradient
uniform sampler2D uEnvironment;  // equirectangular, world z up: u = azimuth from -x, v = 0 at the zenith
in vec2 vUv;
layout(location = 0) out vec4 outColor;

vec3 eyePos(ivec2 p) {
    float d = texelFetch(uDepth, p, 0).r;
    vec2 ndc = (vec2(p) + 0.5) / vec2(textureSize(uDepth, 0)) * 2.0 - 1.0;
    return vec3(ndc.x * d / uProj[0][0], ndc.y * d / uProj[1][1], -d);
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    float d = texelFetch(uDepth, p, 0).r;
    if (d <= 0.0) discard;
    vec3 P = eyePos(p);
    vec3 dx1 = eyePos(p + ivec2(1, 0)) - P, dx0 = P - eyePos(p - ivec2(1, 0));
    vec3 dy1 = eyePos(p + ivec2(0, 1)) - P, dy0 = P - eyePos(p - ivec2(0, 1));
    // A neighbour without fluid reconstructs at depth 0: never the smaller difference there.
    if (texelFetch(uDepth, p + ivec2(1, 0), 0).r <= 0.0) dx1 = dx0;
    if (texelFetch(uDepth, p - ivec2(1, 0), 0).r <= 0.0) dx0 = dx1;
    if (texelFetch(uDepth, p + ivec2(0, 1), 0).r <= 0.0) dy1 = dy0;
    if (texelFetch(uDepth, p - ivec2(0, 1), 0).r <= 0.0) dy0 = dy1;
    vec3 ddx = abs(dx1.z) < abs(dx0.z) ? dx1 : dx0;
    vec3 ddy = abs(dy1.z) < abs(dy0.z) ? dy1 : dy0;
    vec3 n = normalize(cross(ddx, ddy));
    vec3 v = normalize(-P);
    if (dot(n, v) < 0.0) n = -n;

    vec2 tf = texelFetch(uThickness, p, 0).rg;
    float t = tf.r;
    vec2 uv = vUv + n.xy * uRefraction * min(t, 0.2);
    vec3 behind = texture(uScene, uv).rgb;
    vec3 body = uWaterColor;
    float scatter = 1.0 - exp(-8.0 * t);
    if (uField == 1) {
        // The field shows through thin fluid too: scattering saturates within about a particle.
        body = colormap(t > 0.0 ? tf.g / t : 0.0);
        scatter = 1.0 - exp(-60.0 * t);
    }
    vec3 absorbed = behind * exp(-uAbsorption * t);
    vec3 transmitted = uField == 1 ? mix(absorbed, body, scatter) : absorbed + body * scatter;
    vec3 r = reflect(-v, n);
    float up = (uViewToWorld * r).z;  // the reflected ray's elevation, world
    vec3 horizon = vec3(0.55, 0.62, 0.70), zenith = vec3(0.75, 0.85, 0.95);
    vec3 sky = up >= 0.0 ? mix(horizon, zenith, sqrt(up)) : mix(horizon, uBackground, clamp(-4.0 * up, 0.0, 1.0));
    if (uEnvironmentOn == 1) {
        vec3 w = normalize(uViewToWorld * r);
        const float pi = 3.14159265;
        sky = texture(uEnvironment, vec2(atan(w.y, w.x) / (2.0 * pi) + 0.5, acos(clamp(w.z, -1.0, 1.0)) / pi)).rgb;
    }
    float fresnel = 0.02 + 0.98 * pow(1.0 - max(dot(n, v), 0.0), 5.0);
    vec3 l = uLight;
    float spec = pow(max(dot(n, normalize(l + v)), 0.0), 40.0);
    outColor = vec4(mix(transmitted, sky, fresnel) + vec3(0.5 * spec), 1.0);
    vec4 clip = uProj * vec4(P, 1.0);
    gl_FragDepth = clamp(clip.z / clip.w * 0.5 + 0.5, 0.0, 1.0);
}

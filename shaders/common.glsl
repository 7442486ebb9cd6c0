// Shared by every program (prepended after the #version line): the colour map, whose table comes
// from render/colormap.h as a uniform so that it exists once.
uniform vec3 uColormap[9];

vec3 colormap(float f) {
    float s = clamp(f, 0.0, 1.0) * 7.0;
    int i = min(int(s), 7);
    return mix(uColormap[i], uColormap[i + 1], s - float(i));
}

// Shadows from the key light (render/renderer.cpp, renderShadowMap): the fraction of the light
// that reaches a point (view space) and its normal, 3 x 3 percentage-closer filtering; 1 where
// shadows are off or the point lies outside the map.
uniform int uShadows;
uniform sampler2DShadow uShadowMap;
uniform mat4 uViewToShadow;   // view space -> shadow-map coordinates and depth in [0, 1]
uniform float uShadowOffset;  // [m] along the normal, so that a surface does not shadow itself

float shadowAt(vec3 viewPos, vec3 viewNormal) {
    if (uShadows == 0) return 1.0;
    vec4 s = uViewToShadow * vec4(viewPos + viewNormal * uShadowOffset, 1.0);
    vec3 c = s.xyz / s.w;
    if (any(lessThan(c, vec3(0.0))) || any(greaterThan(c, vec3(1.0)))) return 1.0;
    vec2 texel = 1.0 / vec2(textureSize(uShadowMap, 0));
    float lit = 0.0;
    for (int i = -1; i <= 1; ++i)
        for (int j = -1; j <= 1; ++j) lit += texture(uShadowMap, vec3(c.xy + vec2(i, j) * texel, c.z - 1e-4));
    return lit / 9.0;
}

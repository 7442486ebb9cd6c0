// Walls: Lambert and a faint Blinn-Phong highlight from the key light (view space), lit on the side
// the eye sees (a back face turns its normal round). Glass (uGlass = 1): the wall colour at
// uOpacity, more opaque at grazing angles (Schlick's Fresnel term, F0 = 0.04), blended over what
// is behind it.
uniform vec3 uColor;       // the boundary's colour where the vertex has none (or always: uOwnColor)
uniform int uOwnColor;     // 1: uColor wins over a material's colour
uniform vec3 uLight;       // unit, view space, towards the light
uniform float uAmbient;
uniform int uGlass;
uniform float uOpacity;
in vec3 vViewPos;
in vec3 vNormal;
in vec4 vColor;
layout(location = 0) out vec4 outColor;
void main() {
    vec3 n = normalize(vNormal);
    if (!gl_FrontFacing) n = -n;
    vec3 v = normalize(-vViewPos);
    vec3 base = (uOwnColor == 0 && vColor.a > 0.5) ? vColor.rgb : uColor;
    float shadow = uGlass == 1 ? 1.0 : shadowAt(vViewPos, n);
    float diffuse = max(dot(n, uLight), 0.0) * shadow;
    float specular = pow(max(dot(n, normalize(uLight + v)), 0.0), 32.0) * 0.15 * shadow;
    vec3 lit = base * (uAmbient + (1.0 - uAmbient) * diffuse) + vec3(specular);
    if (uGlass == 1) {
        float fresnel = 0.04 + 0.96 * pow(1.0 - abs(dot(n, v)), 5.0);
        outColor = vec4(lit + vec3(2.0 * specular), clamp(uOpacity + (1.0 - uOpacity) * fresnel, 0.0, 1.0));
        return;
    }
    outColor = vec4(lit, 1.0);
}

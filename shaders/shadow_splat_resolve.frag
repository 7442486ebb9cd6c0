// The shadow map's fluid casters from shadow_splat.comp: each texel's nearest depth, depth-tested
// against the walls drawn before it.
layout(std430, binding = 2) readonly buffer Nearest { uint nearest[]; };
uniform int uSize;
void main() {
    uint key = nearest[uint(gl_FragCoord.y) * uint(uSize) + uint(gl_FragCoord.x)];
    if (key == 0xffffffffu) discard;
    gl_FragDepth = uintBitsToFloat(key);
}

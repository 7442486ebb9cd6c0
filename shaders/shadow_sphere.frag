// The sphere's surface nearest the light (light-space z grows towards it): a disc of depths.
uniform mat4 uLightProj;
uniform float uRadius;
in vec2 vUv;
flat in float vZ;
void main() {
    float q = dot(vUv, vUv);
    if (q > 1.0) discard;
    vec4 clip = uLightProj * vec4(0.0, 0.0, vZ + uRadius * sqrt(1.0 - q), 1.0);
    gl_FragDepth = clamp(clip.z / clip.w * 0.5 + 0.5, 0.0, 1.0);
}

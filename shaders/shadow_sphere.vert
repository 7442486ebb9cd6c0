// Shadow map, fluid casters: each particle a square facing the key light (orthographic), its
// centre's light-space position passed on for the sphere's depth.
layout(location = 0) in vec4 aParticle;
uniform mat4 uLightView, uLightProj;
uniform float uRadius;
out vec2 vUv;
flat out float vZ;
void main() {
    vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1)) * 2.0 - 1.0;
    vec3 c = (uLightView * vec4(aParticle.xyz, 1.0)).xyz;
    vUv = corner;
    vZ = c.z;
    gl_Position = uLightProj * vec4(c.xy + corner * uRadius, c.z + uRadius, 1.0);
}

// Sphere impostors: each particle (xyz, colour scalar) is a quad of two triangles, 6 vertices that
// pull the particle from a storage buffer by gl_VertexID (non-instanced: on the NVIDIA driver an
// instanced 4-vertex strip per particle made the 1M-particle pass geometry-bound, 8.5 ms).
// The quad faces the eye and sits at the sphere's nearest distance D - r, sized to the tangent
// cone there, (D - r) r / sqrt(D^2 - r^2): it covers the silhouette exactly under perspective and
// every point of the sphere lies behind it (which the fragment shader's depth_greater relies on).
// Fluid: one vec4 per particle (xyz world position, w colour scalar); boundary samples: two, the
// second their fluid-side normal with w = 1 (uStride = 2).
layout(std430, binding = 0) readonly buffer Particles { vec4 particles[]; };
uniform int uStride;

uniform mat4 uView, uProj;
uniform float uRadius;
uniform vec2 uRange;       // colour scalar at 0 and 1 of the map
uniform vec3 uEye;         // world
uniform int uUniformColor; // 1: draw every particle in uColor (boundary context, no field)
uniform vec3 uColor;

out vec3 vViewPos;
flat out vec3 vCentre;
flat out vec3 vColor;

const int kCornerOf[6] = int[6](0, 1, 2, 2, 1, 3);  // the strip 0 1 2 3 as two triangles

void main() {
    int particle = gl_VertexID / 6;
    int cornerIndex = kCornerOf[gl_VertexID - 6 * particle];
    vec4 aParticle = particles[particle * uStride];
    vec4 aNormal = uStride == 2 ? particles[particle * uStride + 1] : vec4(0.0);
    vec2 corner = vec2(float(cornerIndex & 1), float(cornerIndex >> 1)) * 2.0 - 1.0;
    vec3 c = (uView * vec4(aParticle.xyz, 1.0)).xyz;
    float d = length(c);
    // Walls between the eye and the fluid are not drawn: only samples whose fluid side faces the eye.
    bool hidden = aNormal.w > 0.5 && dot(aNormal.xyz, uEye - aParticle.xyz) <= 0.0;
    if (d <= uRadius * 1.001 || hidden) {
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);  // outside the clip volume: dropped
        return;
    }
    vec3 w = c / d;
    vec3 helper = abs(w.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
    vec3 u = normalize(cross(helper, w));
    vec3 v = cross(w, u);
    float near = d - uRadius;
    float halfSize = near * uRadius / sqrt(d * d - uRadius * uRadius);
    vViewPos = w * near + (u * corner.x + v * corner.y) * halfSize;
    vCentre = c;
    vColor = uUniformColor == 1 ? uColor
                                : colormap((aParticle.w - uRange.x) / (uRange.y - uRange.x));
    gl_Position = uProj * vec4(vViewPos, 1.0);
}

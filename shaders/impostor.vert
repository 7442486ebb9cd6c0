// Sphere impostors: each instance is one particle (xyz, colour scalar) drawn as a 4-vertex strip,
// the quad facing the eye at the sphere's nearest distance (sphere.glsl, tangentQuad): every point
// of the sphere lies behind it, which the fragment shader's depth_greater relies on.
// Point sprites (uPoints = 1, GL_POINTS, one vertex a particle: a few-pixel particle costs a
// vertex, not an instance of four): the sprite is the pixel bounding square of that quad, at the
// depth of the sphere's plane nearest to the eye (z = c.z + r, in front of all of it), and the
// fragment shader takes its ray from gl_FragCoord. The renderer draws points only where no
// particle can be near the eye (Renderer::pointSprites).
layout(location = 0) in vec4 aParticle;  // xyz world position, w colour scalar
layout(location = 1) in vec4 aNormal;    // boundary samples: fluid-side normal, w = 1 + boundary id; fluid: w = 0
layout(location = 2) in float aDensity;  // fluid: rho / rho0

uniform mat4 uView, uProj;
uniform float uRadius;
uniform vec2 uRange;       // colour scalar at 0 and 1 of the map
uniform vec3 uEye;         // world
uniform int uUniformColor; // 1: draw every particle in uColor (boundary context, no field)
uniform vec3 uColor;
uniform uint uSampleMask[8];  // boundary samples: bit b set = boundary b drawn as samples (b < 256)
uniform int uSpray;           // 0 every particle; fluid below uSprayBelow (rho / rho0: spray):
uniform float uSprayBelow;    // 1 dropped (the surface's passes), 2 the only ones drawn
uniform int uPoints;          // 1: a point sprite (above)
uniform vec2 uViewport;       // pixels

#include "sphere.glsl"

out vec3 vViewPos;
flat out vec3 vCentre;
flat out vec3 vColor;
flat out float vField;  // the colour scalar mapped to [0, 1] (the surface's tint)

void main() {
    vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1)) * 2.0 - 1.0;
    vec3 c = (uView * vec4(aParticle.xyz, 1.0)).xyz;
    float d = length(c);
    // Walls between the eye and the fluid are not drawn: only samples whose fluid side faces the eye.
    bool hidden = aNormal.w > 0.5 && dot(aNormal.xyz, uEye - aParticle.xyz) <= 0.0;
    if (aNormal.w > 0.5) {  // and only the boundaries drawn as samples (the others as walls)
        int id = min(int(aNormal.w + 0.5) - 1, 255);
        hidden = hidden || ((uSampleMask[id >> 5] >> uint(id & 31)) & 1u) == 0u;
    }
    if (uSpray != 0 && aNormal.w < 0.5) {
        bool spray = aDensity < uSprayBelow;
        hidden = hidden || (uSpray == 1 ? spray : !spray);
    }
    if (d <= uRadius * 1.001 || hidden) {
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);  // outside the clip volume: dropped
        return;
    }
    vec3 w, u, v;
    float near, halfSize;
    tangentQuad(c, uRadius, w, u, v, near, halfSize);
    vViewPos = w * near + (u * corner.x + v * corner.y) * halfSize;
    vCentre = c;
    if (uPoints == 1) {
        vec2 lo, hi;
        spriteSquare(c, uRadius, uProj, uViewport, lo, hi);
        vec4 front = uProj * vec4(0.0, 0.0, c.z + uRadius, 1.0);
        gl_Position = vec4((lo + hi) / uViewport - 1.0, front.z / front.w, 1.0);
        gl_PointSize = max(hi.x - lo.x, hi.y - lo.y) + 1.0;  // + 1: pixel centres on the rim
    }
    vField = mappedField(aParticle.w, uRange);
    vColor = uUniformColor == 1 ? uColor : colormap(vField);
    if (uPoints == 0) gl_Position = uProj * vec4(vViewPos, 1.0);
}

// Shadow map, wall casters: the walls placed by their pose and seen by the key light. vFacing > 0
// where the camera draws the wall (its fluid side faces the eye: uFluidSide +1 the front side,
// -1 the back side, 0 both), so the near walls and the lid of a closed tank, which are not drawn,
// cast no shadow into it either.
layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 aNormal;
uniform mat4 uLightViewProj, uModel;
uniform vec3 uEye;
uniform float uFluidSide;
out float vFacing;
void main() {
    vec4 w = uModel * vec4(aPosition, 1.0);
    vec3 n = mat3(uModel) * aNormal;
    vFacing = uFluidSide == 0.0 ? 1.0 : uFluidSide * dot(n, uEye - w.xyz);
    gl_Position = uLightViewProj * w;
}

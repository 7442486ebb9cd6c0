// Boundary walls as triangles (render/renderer.cpp, drawWalls): uploaded once in the boundary's
// own frame, placed by its rigid transform uModel (a rotation and translation, so mat3 of it turns
// the normals).
layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in vec4 aColor;  // a mesh material's colour, a = 1; a = 0: none
uniform mat4 uView, uProj, uModel;
out vec3 vViewPos;
out vec3 vNormal;
out vec4 vColor;
void main() {
    vec4 v = uView * uModel * vec4(aPosition, 1.0);
    vViewPos = v.xyz;
    vNormal = mat3(uView * uModel) * aNormal;
    vColor = aColor;
    gl_Position = uProj * v;
}

// The orbit camera of a scene (SceneDesc::camera: target, distance, azimuth, elevation, fov) as
// view and projection matrices, with the projection maths the impostor test checks pixels against.
// World z is up (gravity is -z in every preset). Host-only, no GL.
#pragma once

#include <array>

#include "sim/core/vec.h"
#include "sim/scene.h"

namespace orilla::render {

// Column-major 4x4 (OpenGL's layout): m[col * 4 + row].
struct Mat4 {
    std::array<float, 16> m{};
    static Mat4 identity();
    float& at(int row, int col) { return m[col * 4 + row]; }
    float at(int row, int col) const { return m[col * 4 + row]; }
};
Mat4 operator*(const Mat4& a, const Mat4& b);
Vec4 operator*(const Mat4& a, const Vec4& v);

struct Camera {
    Vec3 eye, target, up;
    float fovY = 0.7f;  // radians, vertical
    float aspect = 1.f;
    float zNear = 0.01f, zFar = 100.f;

    // eye = target + distance (cos el cos az, cos el sin az, sin el); near/far scale with distance.
    static Camera orbit(const CameraDesc& desc, float aspect);
    Mat4 view() const;        // right-handed look-at: the camera looks down -z
    Mat4 projection() const;  // perspective, depth mapped to [-1, 1] (GL convention)
};

// Window coordinates of a world point: pixel x, y (origin top-left, y down, as images are written)
// and the depth-buffer value in [0, 1] (glDepthRange 0..1).
struct ScreenPoint {
    float x, y, depth;
};
ScreenPoint project(const Camera& c, Vec3 world, int width, int height);

}  // namespace orilla::render

#include "render/camera.h"

#include <cmath>

namespace orilla::render {

namespace {
constexpr float kDegree = 3.14159265358979f / 180.f;
Vec3 normalized(Vec3 v) { return v / length(v); }
}  // namespace

Mat4 Mat4::identity() {
    Mat4 r;
    for (int i = 0; i < 4; ++i) r.at(i, i) = 1.f;
    return r;
}

Mat4 operator*(const Mat4& a, const Mat4& b) {
    Mat4 r;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            float s = 0;
            for (int k = 0; k < 4; ++k) s += a.at(i, k) * b.at(k, j);
            r.at(i, j) = s;
        }
    return r;
}

Vec4 operator*(const Mat4& a, const Vec4& v) {
    const float in[4] = {v.x, v.y, v.z, v.w};
    float out[4];
    for (int i = 0; i < 4; ++i)
        out[i] = a.at(i, 0) * in[0] + a.at(i, 1) * in[1] + a.at(i, 2) * in[2] + a.at(i, 3) * in[3];
    return Vec4{out[0], out[1], out[2], out[3]};
}

Camera Camera::orbit(const CameraDesc& d, float aspect) {
    Camera c;
    const float az = d.azimuth * kDegree, el = d.elevation * kDegree;
    c.target = d.target;
    c.eye = d.target + d.distance * makeVec3(std::cos(el) * std::cos(az),
                                             std::cos(el) * std::sin(az), std::sin(el));
    // Looking straight down or up: z cannot be the up vector.
    c.up = std::fabs(std::cos(el)) < 1e-4f ? makeVec3(-std::cos(az), -std::sin(az), 0.f)
                                           : makeVec3(0.f, 0.f, 1.f);
    c.fovY = d.fov * kDegree;
    c.aspect = aspect;
    c.zNear = 0.02f * d.distance;
    c.zFar = 20.f * d.distance;
    return c;
}

Mat4 Camera::view() const {
    const Vec3 f = normalized(target - eye);
    const Vec3 s = normalized(cross(f, up));
    const Vec3 u = cross(s, f);
    Mat4 r = Mat4::identity();
    r.at(0, 0) = s.x, r.at(0, 1) = s.y, r.at(0, 2) = s.z;
    r.at(1, 0) = u.x, r.at(1, 1) = u.y, r.at(1, 2) = u.z;
    r.at(2, 0) = -f.x, r.at(2, 1) = -f.y, r.at(2, 2) = -f.z;
    r.at(0, 3) = -dot(s, eye);
    r.at(1, 3) = -dot(u, eye);
    r.at(2, 3) = dot(f, eye);
    return r;
}

Mat4 Camera::projection() const {
    // gluPerspective.
    const float t = 1.f / std::tan(0.5f * fovY);
    Mat4 r;
    r.at(0, 0) = t / aspect;
    r.at(1, 1) = t;
    r.at(2, 2) = (zFar + zNear) / (zNear - zFar);
    r.at(2, 3) = 2.f * zFar * zNear / (zNear - zFar);
    r.at(3, 2) = -1.f;
    return r;
}

ScreenPoint project(const Camera& c, Vec3 world, int width, int height) {
    const Vec4 clip = c.projection() * (c.view() * toVec4(world, 1.f));
    const float x = clip.x / clip.w, y = clip.y / clip.w, z = clip.z / clip.w;
    return {(x * 0.5f + 0.5f) * width, (0.5f - y * 0.5f) * height, z * 0.5f + 0.5f};
}

}  // namespace orilla::render

// Tiny host/device vector math for kernels (no Eigen inside kernels: it is not device-safe everywhere).
// Vec4 is 16-byte aligned so that the position array can be bound as a GL vertex buffer later.
#pragma once

#include <cmath>

#include "sim/core/platform.h"

namespace orilla {

// "No value yet" for running minima and maxima, and "no surface within reach": a finite float
// (FLT_MAX rounded down), so that it survives arithmetic that infinity would turn into NaN.
constexpr float kHuge = 3.4e38f;

// fminf and fmaxf, inline on the host too: GCC calls libm's for them (it may not assume away
// their NaN rule), which made a container box's distance several calls on the CPU backend. These
// are x86-64 glibc's values bit for bit (minss/maxss: the second of equal operands, so of +0 and
// -0; a NaN operand loses, of two NaNs the first comes back); only a signalling NaN, which no
// arithmetic makes, comes out otherwise (libm quiets it; tests/unit/kernel_test.cpp). On the
// device, the hardware's, as before.
SPH_INLINE float minOf(float a, float b) {
#if defined(__CUDA_ARCH__)
    return fminf(a, b);
#else
    return (a < b || b != b) ? a : b;
#endif
}
SPH_INLINE float maxOf(float a, float b) {
#if defined(__CUDA_ARCH__)
    return fmaxf(a, b);
#else
    return (a > b || b != b) ? a : b;
#endif
}

struct Vec3 {
    float x = 0, y = 0, z = 0;
};

struct alignas(16) Vec4 {
    float x = 0, y = 0, z = 0, w = 0;
};

SPH_INLINE Vec3 makeVec3(float x, float y, float z) { return Vec3{x, y, z}; }
SPH_INLINE Vec3 xyz(const Vec4& a) { return Vec3{a.x, a.y, a.z}; }
SPH_INLINE Vec4 toVec4(const Vec3& a, float w = 0.f) { return Vec4{a.x, a.y, a.z, w}; }

SPH_INLINE Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
SPH_INLINE Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
SPH_INLINE Vec3 operator-(Vec3 a) { return {-a.x, -a.y, -a.z}; }
SPH_INLINE Vec3 operator*(Vec3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
SPH_INLINE Vec3 operator*(float s, Vec3 a) { return {a.x * s, a.y * s, a.z * s}; }
SPH_INLINE Vec3 operator/(Vec3 a, float s) { return {a.x / s, a.y / s, a.z / s}; }
SPH_INLINE Vec3& operator+=(Vec3& a, Vec3 b) { a.x += b.x; a.y += b.y; a.z += b.z; return a; }
SPH_INLINE Vec3& operator-=(Vec3& a, Vec3 b) { a.x -= b.x; a.y -= b.y; a.z -= b.z; return a; }
SPH_INLINE Vec3& operator*=(Vec3& a, float s) { a.x *= s; a.y *= s; a.z *= s; return a; }
SPH_INLINE float dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
SPH_INLINE float length2(Vec3 a) { return dot(a, a); }
SPH_INLINE float length(Vec3 a) { return sqrtf(dot(a, a)); }
SPH_INLINE Vec3 cross(Vec3 a, Vec3 b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
SPH_INLINE Vec3 vmin(Vec3 a, Vec3 b) { return {minOf(a.x, b.x), minOf(a.y, b.y), minOf(a.z, b.z)}; }
SPH_INLINE Vec3 vmax(Vec3 a, Vec3 b) { return {maxOf(a.x, b.x), maxOf(a.y, b.y), maxOf(a.z, b.z)}; }
SPH_INLINE float component(Vec3 a, int axis) { return axis == 0 ? a.x : (axis == 1 ? a.y : a.z); }
SPH_INLINE float& componentRef(Vec3& a, int axis) { return axis == 0 ? a.x : (axis == 1 ? a.y : a.z); }

SPH_INLINE int clampInt(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }
// NaN fails the comparison; infinities exceed the largest float.
SPH_INLINE bool isFinite(float v) { return fabsf(v) <= 3.402823466e38f; }
SPH_INLINE bool isFinite(Vec3 a) { return isFinite(a.x) && isFinite(a.y) && isFinite(a.z); }

}  // namespace orilla

// The cubic spline's properties (the criterion of SPlisHSPlasH's kernel tests,
// Tests/Kernel/KernelTests.cpp): unit integral, zero summed gradient, W >= 0, compact support,
// gradient antisymmetry, and dW/dr equal to the finite difference of W — in 2-D and 3-D, at both
// support factors the project uses. And the inline float min/max the kernels use (vec.h).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <ostream>
#include <random>
#include <vector>

#include "sim/kernel.h"

using namespace orilla;

namespace {

struct Case {
    int dimension;
    float supportFactor;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.dimension << "-D, support " << c.supportFactor; }

class KernelTest : public ::testing::TestWithParam<Case> {};

TEST_P(KernelTest, IntegratesToOneWithZeroGradientSum) {
    const Case c = GetParam();
    const float spacing = 0.1f;
    const CubicSpline k = CubicSpline::make(c.supportFactor * spacing, c.dimension);
    // Midpoint rule on a 50^d grid covering the support, in double.
    const int n = 50;
    const double cell = 2.0 * k.supportRadius / n;
    double integral = 0, gx = 0, gy = 0, gz = 0;
    for (int iz = 0; iz < n; ++iz)
        for (int iy = 0; iy < (c.dimension == 3 ? n : 1); ++iy)
            for (int ix = 0; ix < n; ++ix) {
                const Vec3 r{float(-k.supportRadius + (ix + 0.5) * cell),
                             c.dimension == 3 ? float(-k.supportRadius + (iy + 0.5) * cell) : 0.f,
                             float(-k.supportRadius + (iz + 0.5) * cell)};
                const float d = length(r);
                const double w = k.W(d);
                ASSERT_GE(w, 0.0);
                const double vol = c.dimension == 3 ? cell * cell * cell : cell * cell;
                integral += w * vol;
                const Vec3 g = k.gradW(r, d);
                gx += g.x * vol;
                gy += g.y * vol;
                gz += g.z * vol;
            }
    EXPECT_NEAR(integral, 1.0, 2e-3);  // midpoint rule on 50 cells: error ~1e-3 at the cusp q = 1
    EXPECT_NEAR(gx, 0.0, 1e-4);
    EXPECT_NEAR(gy, 0.0, 1e-4);
    EXPECT_NEAR(gz, 0.0, 1e-4);
}

TEST_P(KernelTest, RadialIntegralIsOneToHighAccuracy) {
    // The same normalisation by a fine 1-D radial quadrature: 4 pi r^2 (3-D) or 2 pi r (2-D).
    const Case c = GetParam();
    const CubicSpline k = CubicSpline::make(c.supportFactor * 0.1f, c.dimension);
    const int n = 200000;
    const double dr = k.supportRadius / n;
    double integral = 0;
    for (int i = 0; i < n; ++i) {
        const double r = (i + 0.5) * dr;
        const double shell = c.dimension == 3 ? 4 * M_PI * r * r : 2 * M_PI * r;
        integral += k.W(float(r)) * shell * dr;
    }
    EXPECT_NEAR(integral, 1.0, 1e-4);
}

TEST_P(KernelTest, CompactSupportAndAntisymmetricGradient) {
    const Case c = GetParam();
    const CubicSpline k = CubicSpline::make(c.supportFactor * 0.1f, c.dimension);
    EXPECT_EQ(k.W(k.supportRadius), 0.f);
    EXPECT_EQ(k.W(1.5f * k.supportRadius), 0.f);
    EXPECT_GT(k.W(0.999f * k.supportRadius), 0.f);
    EXPECT_FLOAT_EQ(k.smoothingLength, 0.5f * k.supportRadius);
    for (float q : {0.1f, 0.5f, 0.99f, 1.01f, 1.5f, 1.9f}) {
        const Vec3 r = Vec3{0.3f, -0.5f, 0.8f} * (q * k.smoothingLength / length(Vec3{0.3f, -0.5f, 0.8f}));
        const float d = length(r);
        const Vec3 g = k.gradW(r, d), gm = k.gradW(-r, d);
        EXPECT_FLOAT_EQ(g.x, -gm.x);
        EXPECT_FLOAT_EQ(g.z, -gm.z);
        // Points towards the centre: W decreases outwards.
        EXPECT_LT(dot(g, r), 0.f);
        // dW/dr against a central difference of W.
        const float e = 1e-3f * k.smoothingLength;
        const float fd = (k.W(d + e) - k.W(d - e)) / (2 * e);
        EXPECT_NEAR(k.dWdr(d), fd, 2e-3f * std::fabs(k.gradSigma));
    }
    EXPECT_EQ(length(k.gradW(Vec3{}, 0.f)), 0.f);
}

INSTANTIATE_TEST_SUITE_P(DimensionsAndSupports, KernelTest,
                         ::testing::Values(Case{2, 2.0f}, Case{2, 2.4f}, Case{3, 2.0f}, Case{3, 2.4f}),
                         [](const auto& info) {
                             return std::to_string(info.param.dimension) + "d_support" +
                                    (info.param.supportFactor == 2.0f ? "20" : "24");
                         });

}  // namespace

// minOf/maxOf (sim/core/vec.h) give the host libm's fminf/fmaxf bit for bit: zeros of either
// sign in either order, infinities, subnormals, quiet NaNs in either place, and random bit
// patterns (a signalling NaN, which no arithmetic makes, is left out: libm quiets it). libm is
// called through volatile pointers: GCC takes fminf as commutative and may swap the operands of a
// direct call, which hides which of two equal operands comes back.
float (*volatile libmMin)(float, float) = ::fminf;
float (*volatile libmMax)(float, float) = ::fmaxf;

TEST(MinMax, InlineFormsAreTheLibmOnesBitForBit) {
    auto bits = [](float f) {
        uint32_t u;
        std::memcpy(&u, &f, 4);
        return u;
    };
    auto signalling = [&](float f) { return f != f && !(bits(f) & 0x00400000u); };
    std::vector<float> v = {0.f, -0.f, 1.f, -1.f, INFINITY, -INFINITY, NAN, -NAN, 1e-45f, -1e-45f, kHuge, 0.5f};
    std::mt19937 rng(7);
    for (int k = 0; k < 20000; ++k) {
        const uint32_t u = rng();
        float f;
        std::memcpy(&f, &u, 4);
        if (!signalling(f)) v.push_back(f);
    }
    v.push_back(v[100]);  // equal operands
    long checked = 0;
    for (size_t a = 0; a < v.size(); a += (a < 12 ? 1 : 97))
        for (size_t b = 0; b < v.size(); b += (b < 12 ? 1 : 89)) {
            const float x = v[a], y = v[b];
            ASSERT_EQ(bits(minOf(x, y)), bits(libmMin(x, y))) << x << " " << y;
            ASSERT_EQ(bits(maxOf(x, y)), bits(libmMax(x, y))) << x << " " << y;
            ++checked;
        }
    EXPECT_GT(checked, 40000);
}

// What the render tests share: one EGL context per test process (a context per test would cost
// llvmpipe's start-up each time), created on first use and current from then on; and particles
// on the host, handed to the renderer as a FluidView.
#pragma once

#include <memory>
#include <vector>

#include "render/egl_context.h"
#include "sim/fluid.h"

namespace orilla::test {

inline render::EglContext& context() {
    static std::unique_ptr<render::EglContext> ctx = std::make_unique<render::EglContext>();
    return *ctx;
}

// Fluid particles at rest at the rest density, on the host.
struct HostParticles {
    std::vector<Vec4> x, v;
    std::vector<float> p, rho;
    void add(Vec3 c) {
        x.push_back(toVec4(c));
        v.push_back(Vec4{});
        p.push_back(0.f);
        rho.push_back(1000.f);
    }
    FluidView view() {
        FluidView f;
        f.n = int(x.size());
        f.x = x.data();
        f.v = v.data();
        f.p = p.data();
        f.rho = rho.data();
        return f;
    }
};

}  // namespace orilla::test

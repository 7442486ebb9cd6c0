// The EGL context the render tests share: one per test process (a context per test would cost
// llvmpipe's start-up each time), created on first use and current from then on.
#pragma once

#include <memory>

#include "render/egl_context.h"

namespace orilla::test {

inline render::EglContext& context() {
    static std::unique_ptr<render::EglContext> ctx = std::make_unique<render::EglContext>();
    return *ctx;
}

}  // namespace orilla::test

// `orilla render --compare GOLDEN_DIR`: each rendered frame against GOLDEN_DIR/<its name> within a
// tolerance (render::compareImages); a frame that differs is kept as OUT/compare/<name>_actual,
// _expected and _diff.png for a person to look at.
#pragma once

#include <string>

#include "render/image.h"

namespace orilla::app {

class GoldenCheck {
public:
    GoldenCheck(std::string goldenDir, std::string outDir, render::Tolerance tolerance);
    // True when `frame` matches its golden frame; `why` says how it compares.
    bool check(const std::string& name, const render::Image& frame, std::string& why);
    long compared() const { return m_compared; }
    long differing() const { return m_differing; }

private:
    std::string m_golden, m_out;
    render::Tolerance m_tolerance;
    long m_compared = 0, m_differing = 0;
};

}  // namespace orilla::app

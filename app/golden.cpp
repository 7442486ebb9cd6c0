#include "app/golden.h"

#include <cstdio>
#include <filesystem>

#include "app/text.h"

namespace fs = std::filesystem;

namespace orilla::app {

GoldenCheck::GoldenCheck(std::string goldenDir, std::string outDir, render::Tolerance tolerance)
    : m_golden(std::move(goldenDir)), m_out(std::move(outDir)), m_tolerance(tolerance) {}

bool GoldenCheck::check(const std::string& name, const render::Image& img, std::string& why) {
    ++m_compared;
    const fs::path golden = fs::path(m_golden) / name;
    bool ok = false;
    if (!fs::exists(golden)) {
        why = golden.string() + ": no golden frame";
    } else {
        const render::Image expected = render::readPng(golden.string());
        const render::Comparison c = render::compareImages(img, expected, m_tolerance);
        ok = c.passed;
        if (!c.sizeMatches)
            why = "size " + std::to_string(img.width) + "x" + std::to_string(img.height) + " vs golden " +
                  std::to_string(expected.width) + "x" + std::to_string(expected.height);
        else
            why = fmt("%.4f%% of pixels differ", 100 * c.badFraction) +
                  fmt(" by more than %.0f", m_tolerance.channel) +
                  fmt(" (allowed %.4f%%)", 100 * m_tolerance.fraction) +
                  fmt(", max channel difference %.0f", c.maxChannelDiff);
        if (!ok) {
            const fs::path cmp = fs::path(m_out) / "compare";
            fs::create_directories(cmp);
            const std::string stem = (cmp / name).replace_extension().string();
            render::writePng(stem + "_actual.png", img);
            render::writePng(stem + "_expected.png", expected);
            if (c.sizeMatches) render::writePng(stem + "_diff.png", c.diff);
        }
    }
    if (!ok) ++m_differing;
    return ok;
}

}  // namespace orilla::app

// `orilla render --compare GOLDEN_DIR`: each rendered frame against GOLDEN_DIR/<its name> within a
// tolerance (render::compareImages); a frame that differs is kept as OUT/compare/<name>_actual,
// _expected and _diff.png for a person to look at, and every result goes to render.json.
// With --update-golden the frames are written into GOLDEN_DIR instead (explicitly: review them).
#pragma once

#include <string>

#include "render/image.h"
#include "sim/params.h"

namespace orilla::app {

class GoldenCheck {
public:
    GoldenCheck(std::string goldenDir, std::string outDir, render::Tolerance tolerance, bool update);
    // True when `frame` matches its golden frame (or was written as the golden frame); `why` says
    // how it compares.
    bool check(const std::string& name, const render::Image& frame, std::string& why);
    // check() and a line on stderr ("compare NAME: ok|DIFFERS|updated: why"); `afterProgress`: the
    // line starts over the progress line of a terminal.
    bool checkAndSay(const std::string& name, const render::Image& frame, bool afterProgress);
    long compared() const { return m_compared; }
    long differing() const { return m_differing; }
    bool updating() const { return m_update; }
    // For render.json: the folder, the tolerance and one entry per frame.
    Json report() const;

private:
    std::string m_golden, m_out;
    render::Tolerance m_tolerance;
    bool m_update = false;
    long m_compared = 0, m_differing = 0;
    Json m_frames = Json::array();
};

}  // namespace orilla::app

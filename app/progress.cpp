#include "app/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

#include "app/cli.h"

namespace orilla::app {

std::string formatDuration(double s) {
    char buf[32];
    if (s < 60) std::snprintf(buf, sizeof(buf), "%.0fs", s);
    else if (s < 3600) std::snprintf(buf, sizeof(buf), "%dm%02ds", int(s) / 60, int(s) % 60);
    else std::snprintf(buf, sizeof(buf), "%dh%02dm", int(s) / 3600, (int(s) % 3600) / 60);
    return buf;
}

ProgressLine::ProgressLine() : m_tty(isatty(STDERR_FILENO)), m_start(wallSeconds()), m_last(m_start) {}

bool ProgressLine::due(bool force) {
    const double now = wallSeconds();
    if (!force && now - m_last < (m_tty ? 0.5 : 10.0)) return false;
    m_last = now;
    return true;
}

double ProgressLine::elapsed() const { return wallSeconds() - m_start; }

std::string ProgressLine::remaining(double fraction) const {
    const double f = std::clamp(fraction, 1e-9, 1.0), t = elapsed();
    return formatDuration(std::max(0.0, t / f - t));
}

}  // namespace orilla::app

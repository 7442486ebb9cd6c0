// The progress line of `run` and `render` (stderr): redrawn in place at most twice a second on a
// terminal, a new line every 10 s into a log, with the time left estimated from the fraction done.
#pragma once

#include <string>

namespace orilla::app {

// 42s, 3m07s, 2h05m.
std::string formatDuration(double seconds);

class ProgressLine {
public:
    ProgressLine();  // starts the clock; a terminal or not, from stderr
    // Whether a line is due now (and, if so, takes the time of it); `force` draws it anyway.
    bool due(bool force);
    double elapsed() const;  // wall seconds since construction
    // The time left when `fraction` (0..1] of the work is done, linear in the elapsed time.
    std::string remaining(double fraction) const;
    bool tty() const { return m_tty; }
    const char* begin() const { return m_tty ? "\r" : ""; }  // before a line: back to its start

private:
    bool m_tty = false;
    double m_start = 0, m_last = 0;
};

}  // namespace orilla::app

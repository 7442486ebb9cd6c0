// Ctrl-C (SIGINT) and SIGTERM stop a command between steps, not in the middle of one: the loops of
// run, render, compare and validate ask interrupted() after each step, close their outputs (the
// metrics and probe files flushed, a snapshot to --resume from, the video finished so it plays)
// and exit with kInterruptedExit. A second signal ends the process at once.
#pragma once

namespace orilla::app {

constexpr int kInterruptedExit = 130;  // 128 + SIGINT, as shells report it

void installInterruptHandler();
bool interrupted();

}  // namespace orilla::app

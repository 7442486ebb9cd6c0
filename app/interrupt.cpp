#include "app/interrupt.h"

#include <csignal>
#include <cstdlib>

namespace orilla::app {

namespace {

volatile std::sig_atomic_t g_interrupted = 0;

extern "C" void onSignal(int) {
    if (g_interrupted) std::_Exit(kInterruptedExit);  // the second one: no more waiting
    g_interrupted = 1;
}

}  // namespace

void installInterruptHandler() {
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
}

bool interrupted() { return g_interrupted != 0; }

}  // namespace orilla::app

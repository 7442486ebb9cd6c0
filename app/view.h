// `orilla view SCENE`: the interactive session (app/interactive.h) in a GLFW window on the
// machine's display. Without a display it says so and points to `orilla serve`.
#pragma once

namespace orilla::app {

// Exit codes: 0 closed (or --frames reached), 1 error (no display, a scene that does not load),
// 2 usage, 130 interrupted.
int viewCommand(int argc, char** argv);

}  // namespace orilla::app

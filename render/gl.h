// The OpenGL 4.3 core API as the renderer uses it: prototypes from Khronos' glcorearb.h, resolved at
// link time against glvnd's libOpenGL (no loader, no window system). Include only in render/.
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/glcorearb.h>

namespace orilla::render {
// Throws Error naming `what` when glGetError reports an error.
void glCheck(const char* what);
}  // namespace orilla::render

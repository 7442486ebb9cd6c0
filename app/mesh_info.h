// `orilla mesh-info FILE --spacing S [--write-samples OUT.ply] [--no-cache]`: what the importer
// and the sampler make of a mesh file (docs/meshes.md).
#pragma once

namespace orilla::app {

int meshInfoCommand(int argc, char** argv);

}  // namespace orilla::app

// orilla_meshgen DIR: writes the procedural meshes of assets/meshes/ (small, checked in).
#include <cstdio>
#include <string>

#include "sim/core/error.h"
#include "sim/mesh/primitives.h"

using namespace orilla;
using namespace orilla::mesh;

int main(int argc, char** argv) {
    if (argc == 3 && std::string(argv[1]) == "--torus-1m") {  // the sampler's timing mesh
        writeStl(makeTorus(0.35f, 0.15f, 1000, 500), argv[2]);   // 1,000,000 triangles
        return 0;
    }
    if (argc != 2) {
        std::fprintf(stderr, "usage: orilla_meshgen DIR | --torus-1m FILE.stl\n");
        return 2;
    }
    const std::string d = argv[1];
    try {
        writeObj(makeBox(Vec3{0, 0, 0}, Vec3{1, 1, 1}), d + "/box.obj");
        writeStl(makeCylinder(0.5f, 1.f, 48), d + "/cylinder.stl");
        writeObj(makeSphere(0.5f, 3), d + "/sphere.obj");
        writeStl(makeTorus(0.35f, 0.15f, 48, 24), d + "/torus.stl");
        writeObj(makeFunnel(0.5f, 0.1f, 0.6f, 48), d + "/funnel.obj");
        writeObj(makeRamp(1.f, 1.f, 0.4f), d + "/ramp.obj");
    } catch (const Error& e) {
        std::fprintf(stderr, "orilla_meshgen: %s\n", e.what());
        return 1;
    }
    return 0;
}

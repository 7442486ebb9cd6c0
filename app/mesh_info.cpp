#include "app/mesh_info.h"

#include <chrono>
#include <cstdio>
#include <string>

#include "app/cli.h"
#include "sim/core/error.h"
#include "sim/mesh/mesh_cache.h"
#include "sim/mesh/mesh_sampler.h"
#include "sim/mesh/primitives.h"

namespace orilla::app {

int meshInfoCommand(int argc, char** argv) {
    Args args(argc, argv, 2);
    std::string file, samplesOut;
    double spacing = 0;
    while (!args.done()) {
        const std::string a = args.next();
        if (a == "--spacing") spacing = args.number("--spacing", 0.0);
        else if (a == "--write-samples") samplesOut = args.value("--write-samples");
        else if (a == "--no-cache") mesh::setCacheEnabled(false);
        else if (!a.empty() && a[0] == '-') throw UsageError("unknown option '" + a + "'");
        else if (!file.empty()) throw UsageError("one file at a time");
        else file = a;
    }
    if (file.empty()) throw UsageError("missing FILE");
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    auto m = mesh::loadMesh(file, mesh::Transform{});  // prints the warnings
    const auto t1 = clock::now();
    const mesh::MeshReport& r = m->report;
    const Vec3 e = r.max - r.min;
    std::printf("file:            %s\n", file.c_str());
    std::printf("triangles:       %zu (imported %zu, degenerate removed %zu), vertices %zu\n",
                m->mesh.triangles.size(), r.inputTriangles, r.degenerate, m->mesh.vertices.size());
    std::printf("bounding box:    [%g, %g, %g] .. [%g, %g, %g] (size %g x %g x %g, diagonal %g)\n",
                r.min.x, r.min.y, r.min.z, r.max.x, r.max.y, r.max.z, e.x, e.y, e.z, length(e));
    std::printf("area:            %g\n", r.area);
    std::printf("watertight:      %s (open edges %zu, non-manifold edges %zu)\n",
                r.watertight ? "yes" : "no", r.boundaryEdges, r.nonManifoldEdges);
    if (r.watertight) std::printf("volume:          %g\n", r.volume);
    std::printf("orientation:     %zu triangles re-oriented, normals %s\n", r.flippedTriangles,
                r.invertedNormals ? "were inside out (flipped)" : "outwards");
    std::printf("import:          %.3f s\n", std::chrono::duration<double>(t1 - t0).count());
    for (const auto& w : r.warnings) std::printf("warning:         %s\n", w.c_str());
    if (spacing <= 0) {
        std::printf("(pass --spacing S to sample the surface and check its coverage)\n");
        return 0;
    }
    mesh::SampleOptions so;
    so.spacing = static_cast<float>(spacing);
    const bool twoSided = r.boundaryEdges > 0;
    const mesh::SurfaceSamples s = mesh::cachedSamples(
        mesh::sampleKey(*m, so, twoSided), [&] { return mesh::sampleSurface(m->mesh, so, nullptr); });
    const auto t2 = clock::now();
    const mesh::Coverage c = mesh::checkCoverage(m->mesh, s.position, so.spacing, 0.1f * so.spacing);
    const auto t3 = clock::now();
    std::printf("samples:         %zu at spacing %g (%zu corners, %zu on edges, %zu on faces); "
                "%.2f x area / spacing^2\n",
                s.position.size(), spacing, s.corners, s.edgeSamples, s.faceSamples,
                s.position.size() / (r.area / (spacing * spacing)));
    std::printf("surface ids:     %d (faces grouped across edges up to 30 degrees)\n", s.groups);
    std::printf("sampling:        %.3f s%s\n", std::chrono::duration<double>(t2 - t1).count(),
                mesh::cacheEnabled() ? " (cache on)" : "");
    std::printf("coverage:        largest gap %.4g = %.3f x spacing at [%g, %g, %g] (%zu test "
                "points, lattice 0.1 spacing; bound 0.75)\n",
                c.largestGap, c.largestGap / spacing, c.where.x, c.where.y, c.where.z, c.testPoints);
    std::printf("nearest sample:  %.3f x spacing on average\n", c.meanNearestSpacing / spacing);
    std::printf("check:           %.3f s\n", std::chrono::duration<double>(t3 - t2).count());
    if (!samplesOut.empty()) {
        mesh::writePlyPoints(s.position, samplesOut);
        std::printf("wrote:           %s\n", samplesOut.c_str());
    }
    if (c.largestGap > 0.75 * spacing) {
        std::fprintf(stderr, "%s: coverage gap %.3f x spacing exceeds 0.75\n", file.c_str(),
                     c.largestGap / spacing);
        return 1;
    }
    return 0;
}

}  // namespace orilla::app

#include "app/exports.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "sim/core/error.h"
#include "sim/export/surface_mesh.h"
#include "sim/simulation.h"

namespace fs = std::filesystem;

namespace orilla::app {

namespace {

constexpr const char* kFluidPrefix = "particles_";
constexpr const char* kBoundaryPrefix = "boundary_";
constexpr const char* kSurfacePrefix = "surface_";
constexpr const char* kFluidPvd = "particles.pvd";
constexpr const char* kBoundaryPvd = "boundary.pvd";

std::string frameFile(const char* prefix, long k, const char* extension) {
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%s%05ld.%s", prefix, k, extension);
    return buf;
}

// The frame number of an export's file name ("particles_00012.vtu" -> 12), -1 for other files.
long frameOf(const std::string& name) {
    for (const std::string prefix : {kFluidPrefix, kBoundaryPrefix, kSurfacePrefix}) {
        if (name.rfind(prefix, 0) != 0) continue;
        const size_t dot = name.find('.', prefix.size());
        if (dot == std::string::npos) return -1;
        const std::string digits = name.substr(prefix.size(), dot - prefix.size());
        const std::string extension = name.substr(dot);
        if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos ||
            (extension != ".vtu" && extension != ".ply" && extension != ".obj"))
            return -1;
        return std::stol(digits);
    }
    return -1;
}

}  // namespace

ExportOptions parseExportFormats(const std::string& list) {
    ExportOptions o;
    std::stringstream s(list);
    std::string item;
    while (std::getline(s, item, ',')) {
        if (item == "vtu") o.vtu = true;
        else if (item == "ply") o.ply = true;
        else if (item == "surface.ply")
            o.surfacePly = true;
        else if (item == "surface.obj")
            o.surfaceObj = true;
        else
            throw UsageError("--export: unknown format '" + item +
                             "': expected a list of vtu, ply, "
                             "surface.ply, surface.obj");
    }
    if (!o.any())
        throw UsageError("--export: expected a list of vtu, ply, surface.ply, surface.obj, got '" + list +
                         "'");
    return o;
}

ParticleExports::ParticleExports(const ExportOptions& what, const std::string& dir, int fps,
                                 std::optional<double> resumedAt, bool keepEarlier)
    : m_what(what), m_dir(dir), m_fps(fps) {
    fs::create_directories(m_dir);
    if (resumedAt) {
        // The resumed run went through this state, so every frame due by then was written.
        m_next = std::max(0l, long(std::floor(*resumedAt * m_fps)) - 1);
        while (due(m_next, *resumedAt)) ++m_next;
    }
    cleanUp(keepEarlier);
}

void ParticleExports::cleanUp(bool keepEarlier) {
    for (const auto& e : fs::directory_iterator(m_dir)) {
        std::string name = e.path().filename().string();
        const bool temporary = name.size() > 4 && name.compare(name.size() - 4, 4, ".tmp") == 0;
        if (temporary) name.resize(name.size() - 4);  // a write that a killed run left behind
        const long k = frameOf(name);
        const bool pvd = name == kFluidPvd || name == kBoundaryPvd;
        bool remove = false;
        if (temporary) remove = k >= 0 || pvd;
        else if (k >= 0) remove = !keepEarlier || k >= m_next;
        else remove = pvd && !keepEarlier;
        if (remove) fs::remove(e.path());
    }
    // The collections keep the frames kept; the pvd is rewritten now, so that it never lists a
    // removed file even if no frame follows.
    auto keep = [&](const char* pvdName, std::vector<PvdEntry>& entries) {
        const std::string path = (fs::path(m_dir) / pvdName).string();
        if (keepEarlier)
            for (const PvdEntry& e : readPvd(path))
                if (const long k = frameOf(e.file); k >= 0 && k < m_next) entries.push_back(e);
        if (fs::exists(path) || !entries.empty()) writePvd(path, entries);
    };
    // Both, whatever this run writes: an earlier run's collection must not name a removed frame.
    keep(kFluidPvd, m_fluidPvd);
    keep(kBoundaryPvd, m_boundaryPvd);
}

void ParticleExports::update(Simulation& sim) {
    if (!due(m_next, sim.time())) return;
    ParticleFrame fluid, boundary;
    if (m_what.particles()) fluid = fluidFrame(sim);
    if (m_what.particles() && m_what.boundary) boundary = boundaryFrame(sim);
    SurfaceMesh surface;
    const SurfaceParams surfaceParams = surfaceParamsOf(sim);
    if (m_what.surface()) surface = fluidSurface(sim);
    const fs::path dir(m_dir);
    for (; due(m_next, sim.time()); ++m_next) {
        if (m_what.surfacePly)
            writeSurfacePly((dir / frameFile(kSurfacePrefix, m_next, "ply")).string(), surface,
                            surfaceParams);
        if (m_what.surfaceObj)
            writeSurfaceObj((dir / frameFile(kSurfacePrefix, m_next, "obj")).string(), surface,
                            surfaceParams);
        if (m_what.vtu) {
            const std::string name = frameFile(kFluidPrefix, m_next, "vtu");
            writeVtu((dir / name).string(), fluid);
            m_fluidPvd.push_back({fluid.time, name});
            if (m_what.boundary) {
                const std::string bname = frameFile(kBoundaryPrefix, m_next, "vtu");
                writeVtu((dir / bname).string(), boundary);
                m_boundaryPvd.push_back({boundary.time, bname});
            }
        }
        if (m_what.ply) {
            writePly((dir / frameFile(kFluidPrefix, m_next, "ply")).string(), fluid);
            if (m_what.boundary)
                writePly((dir / frameFile(kBoundaryPrefix, m_next, "ply")).string(), boundary);
        }
    }
    // After the frames: a collection never names a file that is not there.
    if (m_what.vtu) {
        writePvd((dir / kFluidPvd).string(), m_fluidPvd);
        if (m_what.boundary) writePvd((dir / kBoundaryPvd).string(), m_boundaryPvd);
    }
}

}  // namespace orilla::app

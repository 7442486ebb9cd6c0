// `--export vtu,ply,surface.ply,surface.obj`: the particle series of a run in OUT/exports
// (sim/export/particle_export.h writes the files) and the fluid's surface mesh
// (sim/export/surface_mesh.h). Frame k is the first state with t >= k / output.fps, the frame
// times of `orilla render`; files are particles_NNNNN.vtu|.ply (boundary_NNNNN.* with
// --export-boundary), surface_NNNNN.ply|.obj, and particles.pvd (boundary.pvd) lists the .vtu
// frames with their simulated times.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "app/cli.h"
#include "sim/export/particle_export.h"

namespace orilla {
class Simulation;
}

namespace orilla::app {

// "vtu,ply,surface.ply,surface.obj" (any of them) -> the formats; throws UsageError naming
// --export for an unknown or empty one.
ExportOptions parseExportFormats(const std::string& list);

class ParticleExports {
public:
    // dir: the exports folder (created). resumedAt: the time of the state a resumed run starts
    // from; its frames continue the numbering after the last frame due by then. keepEarlier:
    // the folder is the resumed run's own: the frames before that stay (the later ones belong to
    // the abandoned continuation and are removed); otherwise the run owns the folder and every
    // export already there is removed.
    ParticleExports(const ExportOptions& what, const std::string& dir, int fps,
                    std::optional<double> resumedAt, bool keepEarlier);

    // Writes every frame due at sim.time() (several when one step spans more than 1/fps: the
    // same state under each number, as `orilla render` repeats a frame).
    void update(Simulation& sim);
    long nextFrame() const { return m_next; }

private:
    bool due(long k, double t) const { return t >= double(k) / m_fps - 1e-9; }
    void cleanUp(bool keepEarlier);

    ExportOptions m_what;
    std::string m_dir;
    int m_fps;
    long m_next = 0;
    std::vector<PvdEntry> m_fluidPvd, m_boundaryPvd;
};

}  // namespace orilla::app

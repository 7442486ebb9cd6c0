#include "app/runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "app/build_info.h"
#include "app/interrupt.h"
#include "app/progress.h"
#include "sim/core/error.h"
#include "sim/core/file_io.h"
#include "sim/scene_loader.h"
#include "sim/state_io.h"

namespace fs = std::filesystem;

namespace orilla::app {

namespace {

std::string snapshotName(long step) {
    char buf[64];
    std::snprintf(buf, sizeof(buf), "step_%09ld.bin", step);
    return buf;
}

// The full snapshot with the highest step in dir/snapshots: a render snapshot
// (output.snapshot_precision compact or half) holds no solver state, so a resume continues from
// the latest full one before it (step 0, a stop, the end are always full) and says so; none
// at all is an error naming the latest file.
std::string resumableSnapshot(const std::string& dir, bool quiet) {
    if (!fs::is_directory(fs::path(dir) / "snapshots"))
        throw Error("--resume " + dir + ": no snapshots/ folder there");
    const std::vector<std::string> all = listSnapshots(dir);
    if (all.empty()) throw Error("--resume " + dir + ": snapshots/ holds no snapshot");
    const SnapshotPrecision latest = snapshotPrecision(all.back());
    for (size_t k = all.size(); k-- > 0;) {
        if ((k + 1 == all.size() ? latest : snapshotPrecision(all[k])) == SnapshotPrecision::Full) {
            if (k + 1 < all.size() && !quiet)
                std::fprintf(stderr,
                             "orilla: %s is a %s render snapshot (output.snapshot_precision) and cannot be "
                             "resumed from; continuing from the latest full snapshot, %s\n",
                             all.back().c_str(), enumName(latest), all[k].c_str());
            return all[k];
        }
    }
    throw Error(all.back() + ": a " + std::string(enumName(latest)) +
                " render snapshot (output.snapshot_precision) cannot be resumed from (it holds no "
                "solver state), and no full snapshot is in " +
                dir + "/snapshots");
}

// Keeps the header and the rows whose first column passes `keep`; returns the last kept value.
double truncateCsv(const fs::path& path, const std::function<bool(double)>& keep) {
    double last = -1;
    std::ifstream in(path);
    if (!in) return last;
    std::string header, line, text;
    std::getline(in, header);
    text = header + "\n";
    while (std::getline(in, line)) {
        if (line.empty()) continue;
        const double key = std::strtod(line.c_str(), nullptr);
        if (!keep(key)) break;
        last = key;
        text += line + "\n";
    }
    in.close();
    writeFileAtomic(path.string(), text);
    return last;
}

}  // namespace

Runner::Runner(const RunOptions& options, SceneDesc scene) : m_opt(options), m_scene(std::move(scene)) {
    if (options.exports.surface() && m_scene.dimension != 3)
        throw Error(m_scene.sourcePath +
                    ": --export surface.ply/surface.obj: the surface mesh needs a 3-D "
                    "scene (this one is 2-D)");
    const Backend backend = parseBackend(options.backend);
    m_sim = std::make_unique<Simulation>(m_scene, backend);
    m_sim->setProfiling(options.profile);
    m_probes = std::make_unique<ProbeSet>(m_scene);
    m_out = outDirFor(options, m_scene);
    if (options.steps) m_targetSteps = *options.steps;
    else m_targetTime = options.time ? *options.time : m_scene.time.duration;

    long resumeStep = 0;
    double resumeTime = 0;
    const bool resuming = !options.resumeDir.empty();
    if (resuming) {
        const std::string snap = resumableSnapshot(options.resumeDir, options.quiet);
        try {
            m_sim->setState(readSnapshot(snap));
        } catch (const Error& e) {
            // A scene other than the run's own (other --set, say) makes another state: name the
            // parameters that made this one.
            const fs::path own = fs::path(options.resumeDir) / "params.json";
            std::error_code ec;
            const bool ownScene = fs::equivalent(own, fs::path(options.scenePath), ec);
            // Appended piece by piece: as one expression it trips GCC 12's false -Wrestrict (bug
            // 105329).
            std::string message = snap + ": " + e.what();
            if (fs::exists(own) && !ownScene) {
                message += " (the run was made with ";
                message += own.string();
                message += ": `orilla run --resume ";
                message += options.resumeDir;
                message += "` without SCENE continues with it)";
            }
            throw Error(message);
        }
        resumeStep = m_sim->stepIndex();
        resumeTime = m_sim->time();
        if (!options.quiet)
            std::fprintf(stderr, "resuming from %s (step %ld, t = %.6g s)\n", snap.c_str(),
                         resumeStep, resumeTime);
    }
    openOutputs(resuming, resumeStep, resumeTime);
    if (m_exports) m_exports->update(*m_sim);  // frame 0 of a fresh run
    if (!resuming) writeSnapshot();  // step 0: a diverging run always has a good snapshot to keep
    m_startStep = m_sim->stepIndex();
    m_progress = ProgressLine();  // the run's wall time starts here, after the set-up
}

std::string Runner::outDirFor(const RunOptions& options, const SceneDesc& scene) {
    const std::string name = scene.name.empty() ? fs::path(options.scenePath).stem().string() : scene.name;
    return !options.outDir.empty() ? options.outDir
                                   : (!options.resumeDir.empty() ? options.resumeDir : "out/" + name);
}

Runner::~Runner() {
    if (m_metrics) std::fclose(m_metrics);
    for (std::FILE* f : m_probeFiles)
        if (f) std::fclose(f);
    if (m_profiles) std::fclose(m_profiles);
}

void Runner::openOutputs(bool resuming, long resumeStep, double resumeTime) {
    fs::create_directories(fs::path(m_out) / "probes");
    fs::create_directories(fs::path(m_out) / "snapshots");
    const bool sameFolder = resuming && fs::equivalent(fs::path(m_out), fs::path(m_opt.resumeDir));
    if (!resuming || !sameFolder) {
        // A fresh run owns its folder: old snapshots would mix with this run's.
        for (const auto& e : fs::directory_iterator(fs::path(m_out) / "snapshots"))
            if (e.path().extension() == ".bin") fs::remove(e.path());
    } else {
        // Render snapshots after the full one resumed from belong to the abandoned continuation
        // (this run writes them again).
        for (const std::string& path : listSnapshots(m_out))
            if (fs::path(path).filename().string() > snapshotName(resumeStep)) fs::remove(path);
    }
    if (m_opt.exports.any())
        m_exports = std::make_unique<ParticleExports>(
            m_opt.exports, (fs::path(m_out) / "exports").string(), exportFps(),
            resuming ? std::optional<double>(resumeTime) : std::nullopt, resuming && sameFolder);

    // Effective parameters: a loadable scene, and what was derived from it.
    writeFileAtomic((fs::path(m_out) / "params.json").string(), sceneToJson(m_scene).dump(2) + "\n");
    const DerivedParams& d = m_sim->derived();
    Json run;
    run["scene"] = m_opt.scenePath;
    run["overrides"] = m_opt.overrides;
    run["backend"] = backendName(m_sim->backend());
    run["device"] = deviceDescription(m_sim->backend());
    run["commit"] = buildCommit();
    run["fluid_particles"] = m_sim->fluidCount();
    run["boundary_particles"] = m_sim->boundaryCount();
    run["boundary_model"] = m_sim->boundaryModelName();
    run["derived"] = {{"mass", d.mass},
                      {"particle_radius", d.particleRadius},
                      {"support_radius", d.supportRadius},
                      {"smoothing_length", d.smoothingLength},
                      {"sound_speed", d.soundSpeed},
                      {"reference_height", d.referenceHeight},
                      {"boundary_spacing", d.boundarySpacing},
                      {"boundary_sample_offset", d.boundarySampleOffset},
                      {"fill_clearance", d.fillClearance},
                      {"domain_min", {d.domain.min.x, d.domain.min.y, d.domain.min.z}},
                      {"domain_max", {d.domain.max.x, d.domain.max.y, d.domain.max.z}}};
    if (resuming) run["resumed_from_step"] = resumeStep;
    run["snapshot_precision"] = enumName(m_scene.output.snapshotPrecision);
    run["wall_lanes"] = m_sim->wallLanes();  // search.wall_lanes as resolved (auto's choice)
    if (m_exports) {
        Json formats = Json::array();
        if (m_opt.exports.vtu) formats.push_back("vtu");
        if (m_opt.exports.ply) formats.push_back("ply");
        if (m_opt.exports.surfacePly) formats.push_back("surface.ply");
        if (m_opt.exports.surfaceObj) formats.push_back("surface.obj");
        run["exports"] = {{"formats", formats}, {"boundary", m_opt.exports.boundary},
                          {"fps", exportFps()}, {"first_frame", m_exports->nextFrame()}};
        if (m_opt.exports.surface())
            run["exports"]["surface"] = {{"field", "normalised cubic-spline colour field"},
                                         {"iso", m_scene.output.surfaceIso},
                                         {"support_spacings", m_scene.output.surfaceSupport},
                                         {"cell_spacings", m_scene.output.surfaceCell},
                                         {"method", "marching tetrahedra (6 Kuhn tetrahedra per cell)"}};
    }
    run["status"] = "running";
    m_runInfo = run.dump();
    writeFileAtomic((fs::path(m_out) / "run.json").string(), run.dump(2) + "\n");

    const fs::path metricsPath = fs::path(m_out) / "metrics.csv";
    const auto& probes = m_probes->probes();
    if (resuming && sameFolder) {
        truncateCsv(metricsPath, [&](double step) { return step <= resumeStep; });
        double lastProbe = -1;
        for (const auto& p : probes)
            lastProbe = std::max(lastProbe, truncateCsv(fs::path(m_out) / "probes" / (p.name + ".csv"),
                                                        [&](double t) { return t < resumeTime; }));
        m_nextProbe = lastProbe < 0 ? 0 : lastProbe + m_scene.output.probeInterval;
        const double lastProfile = truncateCsv(fs::path(m_out) / "profiles.csv",
                                               [&](double t) { return t < resumeTime; });
        m_nextProfile = lastProfile < 0 ? 0 : lastProfile + m_scene.output.profileInterval;
    }
    const bool append = resuming && sameFolder && fs::exists(metricsPath);
    m_metrics = std::fopen(metricsPath.string().c_str(), append ? "a" : "w");
    if (!m_metrics) throw Error(metricsPath.string() + ": cannot write");
    if (!append) {
        std::fprintf(m_metrics,
                     "step,time,dt,ms_step,density_error_mean,density_error_max,iterations,"
                     "converged,kinetic_energy,cfl_max,penetrating,lost,overlapping,first_layer_gap,rejected,"
                     "density_error_max_near_wall,density_error_max_bulk");
        for (const auto& n : m_sim->modelMetricNames()) std::fprintf(m_metrics, ",%s", n.c_str());
        for (const auto& n : m_probes->profileMetricNames()) std::fprintf(m_metrics, ",%s", n.c_str());
        std::fprintf(m_metrics, "\n");
    }
    if (!m_probes->profileProbes().empty()) {
        const fs::path path = fs::path(m_out) / "profiles.csv";
        const bool app = append && fs::exists(path);
        m_profiles = std::fopen(path.string().c_str(), app ? "a" : "w");
        if (!m_profiles) throw Error(path.string() + ": cannot write");
        if (!app)
            std::fprintf(m_profiles, "time,profile,d_lo_dp,d_hi_dp,density_ratio,pressure,"
                                     "hydrostatic,pressure_ratio\n");
    }
    for (const auto& p : probes) {
        if (p.type == ProbeType::WallProfile) {
            m_probeFiles.push_back(nullptr);
            continue;
        }
        const fs::path path = fs::path(m_out) / "probes" / (p.name + ".csv");
        const bool app = append && fs::exists(path);
        std::FILE* f = std::fopen(path.string().c_str(), app ? "a" : "w");
        if (!f) throw Error(path.string() + ": cannot write");
        if (!app) std::fprintf(f, "time,%s\n", ProbeSet::columnName(*p.type));
        m_probeFiles.push_back(f);
    }
    const double every = m_scene.output.snapshotEvery;
    m_nextSnapshot = every > 0 ? (std::floor(m_sim->time() / every + 1e-9) + 1) * every : 0;
}

bool Runner::finished() const {
    if (m_targetSteps >= 0) return m_sim->stepIndex() >= m_targetSteps;
    return m_sim->time() >= m_targetTime * (1 - 1e-12);
}

void Runner::writeMetricsRow(const StepStats& s) {
    std::fprintf(m_metrics, "%ld,%.9g,%.6g,%.4g,%.6g,%.6g,%d,%d,%.9g,%.5g,%ld,%ld,%ld,%.4g,%d,%.6g,%.6g",
                 s.step, s.time, s.dt, s.msStep, s.densityErrorMean, s.densityErrorMax, s.iterations,
                 s.converged ? 1 : 0, s.kineticEnergy, s.cflMax, s.penetrating, s.lost,
                 s.overlapping, s.firstLayerGap, s.rejected, s.densityErrorMaxNearWall,
                 s.densityErrorMaxBulk);
    for (double v : s.modelMetrics) std::fprintf(m_metrics, ",%.6g", v);
    if (!m_probes->profileProbes().empty()) {
        // Profiles at the evaluation state of the step, every step (metrics.csv) and every
        // output.profile_interval (profiles.csv).
        const std::vector<WallProfile> profiles = m_probes->profiles(*m_sim);
        for (double v : ProbeSet::profileMetrics(profiles)) std::fprintf(m_metrics, ",%.6g", v);
        const double t = m_sim->evalTime();
        if (t >= m_nextProfile - 1e-12) {
            const auto& names = m_probes->profileProbes();
            for (size_t q = 0; q < profiles.size(); ++q) {
                const WallProfile& p = profiles[q];
                for (size_t b = 0; b < p.density.size(); ++b)
                    std::fprintf(m_profiles, "%.9g,%s,%.4g,%.4g,%.6g,%.6g,%.6g,%.6g\n", t,
                                 names[q].name.c_str(), b * WallProfile::kBin,
                                 (b + 1) * WallProfile::kBin, p.density[b], p.pressure[b],
                                 p.hydrostatic[b], p.pressure[b] / p.hydrostatic[b]);
            }
            m_nextProfile = t + m_scene.output.profileInterval;
        }
    }
    std::fprintf(m_metrics, "\n");
}

void Runner::sampleProbes() {
    if (m_probeFiles.empty()) return;
    const double t = m_sim->evalTime();
    if (t < m_nextProbe - 1e-12) return;
    const std::vector<double> values = m_probes->sample(*m_sim);
    for (size_t i = 0; i < values.size(); ++i)
        if (m_probeFiles[i]) std::fprintf(m_probeFiles[i], "%.9g,%.9g\n", t, values[i]);
    m_nextProbe = t + m_scene.output.probeInterval;
}

void Runner::writeSnapshot(bool periodic) {
    const std::string path =
        (fs::path(m_out) / "snapshots" / snapshotName(m_sim->stepIndex())).string();
    const SnapshotPrecision precision = m_scene.output.snapshotPrecision;
    if (periodic && precision != SnapshotPrecision::Full) {
        RenderSnapshotInfo info;
        info.precision = precision;
        info.spacing = m_scene.fluid.spacing;
        info.restDensity = m_scene.fluid.restDensity;
        info.evaluated = m_sim->stepIndex() > 0;
        writeRenderSnapshot(path, m_sim->state(), info.evaluated ? m_sim->density() : std::vector<float>{},
                            info);
    } else {
        orilla::writeSnapshot(path, m_sim->state());
    }
    // Outputs on disk agree with the snapshot: a resume continues them.
    std::fflush(m_metrics);
    for (std::FILE* f : m_probeFiles)
        if (f) std::fflush(f);
    if (m_profiles) std::fflush(m_profiles);
}

void Runner::progress(bool force) {
    if (m_opt.quiet || !m_progress.due(force)) return;
    const StepStats& s = m_sim->stats();
    const double fraction = m_targetSteps >= 0
                                ? double(m_sim->stepIndex() - m_startStep) /
                                      std::max(1l, m_targetSteps - m_startStep)
                                : m_sim->time() / std::max(1e-12, m_targetTime);
    std::fprintf(stderr, "%sstep %ld  t %.4f s  %.2f ms/step  iter %d  rho err %.2f%%  ETA %s%s",
                 m_progress.begin(), s.step, s.time, s.msStep, s.iterations, 100 * s.densityErrorMean,
                 m_progress.remaining(fraction).c_str(), m_progress.tty() ? "   " : "\n");
}

bool Runner::advance() {
    if (finished()) return false;
    m_sim->step();
    m_listPredictedSteps += m_sim->stats().listPredictedDensity;
    writeMetricsRow(m_sim->stats());
    sampleProbes();
    // Before the snapshot: a resume from it finds every frame due by then written.
    if (m_exports) m_exports->update(*m_sim);
    const double every = m_scene.output.snapshotEvery;
    if (every > 0 && m_sim->time() >= m_nextSnapshot - 1e-12) {
        writeSnapshot(true);
        m_nextSnapshot = (std::floor(m_sim->time() / every + 1e-9) + 1) * every;
    }
    progress(false);
    return !finished();
}

// run.json says how the run ended: completed (with the steps and time reached), diverged,
// interrupted or failed (with the message), so that an output folder describes itself.
void Runner::writeStatus(const std::string& status, const std::string& message) {
    Json run = Json::parse(m_runInfo);
    run["status"] = status;
    if (!message.empty()) run["message"] = message;
    run["steps"] = m_sim->stepIndex();
    run["time"] = m_sim->time();
    run["wall_seconds"] = m_progress.elapsed();
    // What search.list_predicted_density = auto chose, over the steps this command took.
    run["predicted_density_list_steps"] = m_listPredictedSteps;
    if (m_opt.profile)
        for (const auto& [pass, ms] : passMsPerStep()) run["pass_ms"][pass] = ms;
    writeFileAtomic((fs::path(m_out) / "run.json").string(), run.dump(2) + "\n");
}

// Everything written so far reaches the files, so that a reader of the folder (compare and
// validate read it while the Runner lives) sees the whole run.
void Runner::flushOutputs() {
    std::fflush(m_metrics);
    for (std::FILE* f : m_probeFiles)
        if (f) std::fflush(f);
    if (m_profiles) std::fflush(m_profiles);
}

// --profile: where a step's time goes, per pass [ms per step over this invocation's steps; none
// before a step].
std::map<std::string, double> Runner::passMsPerStep() const {
    std::map<std::string, double> out;
    const long steps = m_sim->stepIndex() - m_startStep;
    if (steps > 0)
        for (const auto& [pass, ms] : m_sim->passTimes()) out[pass] = ms / double(steps);
    return out;
}

void Runner::markDiverged(const std::string& message) {
    flushOutputs();
    writeStatus("diverged", message);
}

void Runner::finish() {
    writeSnapshot();
    flushOutputs();
    writeStatus("completed", "");
    if (m_opt.profile && !m_opt.quiet) {
        std::fprintf(stderr, "ms per step by pass (--profile: the device synchronised after each):\n");
        for (const auto& [pass, ms] : passMsPerStep())
            std::fprintf(stderr, "  %-22s %9.4f\n", pass.c_str(), ms);
    }
    if (!m_opt.quiet) {
        progress(true);
        if (m_progress.tty()) std::fprintf(stderr, "\n");
        const double wall = m_progress.elapsed();
        const long steps = m_sim->stepIndex() - m_startStep;
        std::fprintf(stderr,
                     "done: %ld steps to t = %.4f s in %.1f s wall (%.3g particle-steps/s, %s, "
                     "%d fluid + %d boundary particles) -> %s\n",
                     steps, m_sim->time(), wall, steps * double(m_sim->fluidCount()) / std::max(wall, 1e-9),
                     deviceDescription(m_sim->backend()).c_str(), m_sim->fluidCount(),
                     m_sim->boundaryCount(), m_out.c_str());
    }
}

void Runner::markInterrupted() {
    writeSnapshot();
    flushOutputs();
    writeStatus("interrupted", "stopped by a signal; continue with --resume " + m_out);
}

void Runner::markFailed(const std::string& message) {
    flushOutputs();
    writeStatus("failed", message);
}

int Runner::run() {
    try {
        while (advance()) {
            if (!interrupted()) continue;
            if (m_progress.tty() && !m_opt.quiet) std::fprintf(stderr, "\n");
            markInterrupted();
            std::fprintf(stderr, "orilla run: interrupted at step %ld (t = %.6g s); continue with --resume %s\n",
                         m_sim->stepIndex(), m_sim->time(), m_out.c_str());
            return kInterruptedExit;
        }
        finish();
        return 0;
    } catch (const DivergenceError& e) {
        if (m_progress.tty() && !m_opt.quiet) std::fprintf(stderr, "\n");
        std::fprintf(stderr, "orilla run: %s: %s\n", m_opt.scenePath.c_str(), e.what());
        std::fprintf(stderr, "orilla run: the last good snapshot is kept in %s/snapshots\n",
                     m_out.c_str());
        markDiverged(e.what());
        return 3;
    } catch (const std::exception& e) {
        if (m_progress.tty() && !m_opt.quiet) std::fprintf(stderr, "\n");
        markFailed(e.what());
        throw;
    }
}

std::vector<std::string> listSnapshots(const std::string& dir) {
    std::vector<std::string> paths;
    const fs::path snaps = fs::path(dir) / "snapshots";
    if (!fs::is_directory(snaps)) return paths;
    for (const auto& e : fs::directory_iterator(snaps)) {
        const std::string name = e.path().filename().string();
        if (name.rfind("step_", 0) == 0 && e.path().extension() == ".bin") paths.push_back(e.path().string());
    }
    std::sort(paths.begin(), paths.end());  // zero-padded step numbers
    return paths;
}

int runCommand(const RunOptions& options) {
    Runner runner(options, loadScene(options.scenePath, options.overrides));  // loaded once
    return runner.run();
}

}  // namespace orilla::app

// `orilla run`: simulate a scene and write its outputs (metrics.csv, probes/*.csv, params.json,
// run.json, snapshots/, with --export exports/) into one folder. The Runner is the frame loop
// `orilla render` builds on: it owns the simulation and its writers, and advance() takes one step.
#pragma once

#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "app/cli.h"
#include "app/exports.h"
#include "app/progress.h"
#include "sim/probes.h"
#include "sim/simulation.h"

namespace orilla::app {

class Runner {
public:
    // With the scene loaded from options.scenePath and options.overrides (run.json and
    // params.json record those; loadScene, app/cli.h).
    Runner(const RunOptions& options, SceneDesc scene);
    ~Runner();

    // Steps until the target (steps or time) is reached. Returns the process exit code:
    // 0 done, 3 diverged (the message is printed, the last good snapshot kept), kInterruptedExit
    // after a signal. Any other error of a step (a device error, a file that cannot be written)
    // is rethrown after run.json says "failed" with its message: run.json always tells how the
    // run ended.
    int run();
    // One step with its outputs; false when the target is reached.
    bool advance();
    bool finished() const;
    void finish();  // final snapshot and summary
    // After advance() threw a DivergenceError: metrics flushed, run.json says diverged (the last
    // good snapshot stays).
    void markDiverged(const std::string& message);
    // After a signal (app/interrupt.h): a snapshot of the state after the last step (to --resume
    // from), the files flushed, run.json says interrupted.
    void markInterrupted();
    // After any other error of a step: the files flushed, run.json says failed (with the message).
    void markFailed(const std::string& message);

    // The folder a run writes: --out, else the --resume folder, else out/<scene name>.
    static std::string outDirFor(const RunOptions& options, const SceneDesc& scene);

    Simulation& simulation() { return *m_sim; }
    const std::string& outDir() const { return m_out; }

private:
    void openOutputs(bool resuming, long resumeStep, double resumeTime);
    void flushOutputs();
    void writeMetricsRow(const StepStats& s);
    void sampleProbes();
    // periodic: an output.snapshot_every snapshot, at output.snapshot_precision (the others are full).
    void writeSnapshot(bool periodic = false);
    void progress(bool force);
    int exportFps() const { return m_opt.exports.fps > 0 ? m_opt.exports.fps : m_scene.output.fps; }

    RunOptions m_opt;
    SceneDesc m_scene;
    std::unique_ptr<Simulation> m_sim;
    std::unique_ptr<ProbeSet> m_probes;
    std::unique_ptr<ParticleExports> m_exports;  // --export: null without
    std::string m_out;
    std::string m_runInfo;  // run.json as written at the start; its status is updated at the end
    void writeStatus(const std::string& status, const std::string& message);
    std::map<std::string, double> passMsPerStep() const;
    std::FILE* m_metrics = nullptr;
    std::vector<std::FILE*> m_probeFiles;  // one per probe in scene order (null: wall_profile)
    std::FILE* m_profiles = nullptr;       // profiles.csv (wall_profile probes)
    double m_nextProfile = 0;
    long m_targetSteps = -1;
    double m_targetTime = 0;
    double m_nextProbe = 0, m_nextSnapshot = 0;
    long m_startStep = 0;
    long m_listPredictedSteps = 0;  // this run's steps whose predicted density read the list
    ProgressLine m_progress;
};

int runCommand(const RunOptions& options);
// DIR/snapshots/step_*.bin in step order.
std::vector<std::string> listSnapshots(const std::string& dir);

}  // namespace orilla::app

#include "app/render_command.h"

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include "app/golden.h"
#include "app/interrupt.h"
#include "app/render_frames.h"
#include "app/render_output.h"
#include "app/runner.h"
#include "sim/core/error.h"
#include "sim/camera_path.h"
#include "sim/core/memory.h"
#include "sim/scene_loader.h"
#include "sim/state_io.h"

namespace fs = std::filesystem;

namespace orilla::app {

// [SECTION] options ---------------------------------------------------------------------------

RenderOptions parseRenderOptions(int argc, char** argv) {
    RenderOptions o;
    parseSceneCommand(argc, argv, 2, o.run, [&](const std::string& a, Args& args) {
        if (a == "--frames") {
            o.frames = args.integer("--frames", 1);
        } else if (a == "--fps") {
            o.fps = int(args.integer("--fps", 1));
        } else if (a == "--size") {
            const auto [w, h] = parseSize("--size", args.value("--size"), 16);
            o.width = w;
            o.height = h;
        } else if (a == "--color") {
            o.color = args.value("--color");
            render::parseColorField(*o.color);
        } else if (a == "--range") {
            const auto [lo, hi] = parseRange("--range", args.value("--range"));
            o.rangeMin = lo;
            o.rangeMax = hi;
        } else if (a == "--overlay") {
            o.overlay = true;
        } else if (a == "--supersample") {
            o.supersample = int(args.integer("--supersample", 1));
            if (o.supersample > 4) throw UsageError("--supersample: at most 4");
        } else if (a == "--surface") {
            o.surface = true;
        } else if (a == "--no-colorbar") {
            o.colorBar = false;
        } else if (a == "--video") {
            o.video = args.value("--video");
            std::string ext = fs::path(o.video).extension().string();
            for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
            if (ext != ".mp4")
                throw UsageError("--video " + o.video +
                                 ": only .mp4 can be written (H.264 in an MP4 container)");
        } else if (a == "--overwrite") {
            o.overwrite = true;
        } else if (a == "--update-golden") {
            o.updateGolden = true;
        } else if (a == "--compare") {
            o.compareDir = args.value("--compare");
        } else if (a == "--tolerance") {
            const std::string v = args.value("--tolerance");
            int c = 0;
            double f = o.tolerance.fraction;
            char tail = 0;
            const int n = std::sscanf(v.c_str(), "%d,%lf%c", &c, &f, &tail);
            if ((n != 1 && n != 2) || c < 0 || c > 255 || f < 0 || f > 1)
                throw UsageError("--tolerance: expected CHANNEL[,FRACTION] (0..255, 0..1), got '" + v + "'");
            o.tolerance.channel = c;
            o.tolerance.fraction = f;
        } else if (a == "--timing") {
            o.timing = true;
        } else if (a == "--from") {
            o.fromDir = args.value("--from");
        } else if (a == "--encode-threads") {
            o.encodeThreads = int(args.integer("--encode-threads", 0));
            if (*o.encodeThreads > 64) throw UsageError("--encode-threads: at most 64");
        } else {
            return false;
        }
        return true;
    });
    if (o.frames && (o.run.time || o.run.steps))
        throw UsageError("--frames excludes --time and --steps");
    if (!o.fromDir.empty()) {
        if (!o.run.resumeDir.empty() || o.run.time || o.run.steps)
            throw UsageError("--from excludes --resume, --time and --steps (it renders the snapshots there)");
        if (!fs::is_directory(fs::path(o.fromDir) / "snapshots"))
            throw Error("--from " + o.fromDir + ": no snapshots/ folder there");
    }
    if (o.updateGolden && o.compareDir.empty())
        throw UsageError("--update-golden: needs --compare DIR (the folder of golden frames to write)");
    if (!o.compareDir.empty() && !o.updateGolden && !fs::is_directory(o.compareDir))
        throw Error("--compare " + o.compareDir + ": not a folder of golden frames");
    return o;
}

// [SECTION] the frame loop --------------------------------------------------------------------

namespace {

// The run under the render: quiet (the render prints its own progress), stopped by the frame loop,
// exports at the frame times.
RunOptions runOptionsFor(const RenderOptions& o, int fps) {
    RunOptions r = o.run;
    r.quiet = true;
    r.steps.reset();
    r.time = 1e300;
    r.exports.fps = fps;
    return r;
}

enum class Advance { Due, StepsDone, Interrupted };

// Steps until frame `due`'s time, --steps or a signal.
Advance advanceTo(Runner& runner, const FrameSchedule& schedule, double due) {
    Simulation& sim = runner.simulation();
    while (sim.time() < due - 1e-9) {
        if (interrupted()) return Advance::Interrupted;
        if (schedule.steps && sim.stepIndex() >= *schedule.steps) return Advance::StepsDone;
        runner.advance();
    }
    return interrupted() ? Advance::Interrupted : Advance::Due;
}

// The views a render draws: the scene's named views, or its one camera (name "": OUT/frames/).
// Each has its sink (frames folder and video).
struct RenderView {
    std::string name;
    CameraDesc camera;  // the path: cameraAt() gives each frame's pose
    std::unique_ptr<FrameSink> sink;
};

std::vector<RenderView> renderViews(const SceneDesc& scene, const std::string& out, const RenderPlan& plan) {
    std::vector<RenderView> views;
    if (scene.views.empty()) views.push_back({"", scene.camera, nullptr});
    for (const ViewDesc& v : scene.views) views.push_back({v.name, v.camera, nullptr});
    // The videos open here (and, continuing, take the earlier frames).
    for (RenderView& v : views) v.sink = std::make_unique<FrameSink>(out, plan, v.name);
    return views;
}

void finishSinks(std::vector<RenderView>& views) {
    for (RenderView& v : views) v.sink->finish();
}

// "OUT/frames and FILE.mp4", with views "OUT/frames/{a,b} and FILE_{a,b}.mp4".
std::string outputsText(const std::vector<RenderView>& views, const std::string& out, const RenderPlan& plan) {
    const bool video = views.front().sink->hasVideo();
    if (views.size() == 1 && views.front().name.empty())
        return out + "/frames" + (video ? " and " + plan.video : "");
    std::string names;
    for (const RenderView& v : views) names += (names.empty() ? "" : ",") + v.name;
    std::string text = out + "/frames/{" + names + "}";
    if (video) {
        const std::string stem = fs::path(plan.video).replace_extension().string();
        text += " and " + stem + "_{" + names + "}" + fs::path(plan.video).extension().string();
    }
    return text;
}

// One frame of the schedule, at simulated time `time`: drawn once per view with the view's
// camera at that time, compared with its golden, handed to the view's sink, timed, and shown on
// the progress line as frame k + 1.
void renderFrame(long k, double time, std::vector<RenderView>& views, Simulation& sim, int fps,
                 FrameDrawer& drawer, GoldenCheck* golden, RenderTimings& timings, RenderProgress& progress) {
    for (RenderView& v : views) {
        const double f0 = wallSeconds();
        render::Image img = drawer.draw(sim, fps, cameraAt(v.camera, time));
        if (golden) golden->checkAndSay(viewFrameName(v.name, k), img, progress.onTerminal());
        const double w0 = wallSeconds();
        v.sink->write(k, std::move(img));
        timings.add(drawer.renderer().timings(), (wallSeconds() - w0) * 1e3, (wallSeconds() - f0) * 1e3);
    }
    progress.show(k + 1, sim, false);
}

}  // namespace

// --from RUN_DIR: the snapshots of a run (`orilla run --set output.snapshot_every=1/fps` saves
// them at the video rate), one frame each in step order, drawn with this command's camera, field
// and shading; nothing is simulated (a frame coloured by density or pressure evaluates them on
// a copy, as at any snapshot).
int renderFromRun(const RenderOptions& o) {
    const SceneDesc scene = loadScene(o.run.scenePath, o.run.overrides);
    const std::string out = o.run.outDir.empty() ? o.fromDir : o.run.outDir;
    const std::vector<std::string> snapshots = listSnapshots(o.fromDir);
    if (snapshots.empty()) throw Error("--from " + o.fromDir + ": snapshots/ holds no snapshot");
    const RenderPlan plan = planRender(o, scene, out);
    FrameDrawer drawer(o, scene, plan.width, plan.height);
    std::vector<RenderView> views = renderViews(scene, out, plan);
    if (plan.framesToRemove) clearEarlierFrames(out);
    Simulation sim(scene, parseBackend(o.run.backend));
    // Full snapshots and render snapshots (output.snapshot_precision) alike; a render snapshot
    // after step 0 brings its step's density and pressure, drawn as they are.
    auto load = [&](const std::string& path) {
        try {
            const SimState s = readSnapshot(path);
            sim.setState(s);
            drawer.loaded(sim, !s.rho.empty());
            return !s.rho.empty();
        } catch (const Error& e) {
            throw Error(path + ": " + e.what());
        }
    };
    const bool firstEvaluated = load(snapshots.front());
    drawer.attach(sim);
    drawer.loaded(sim, firstEvaluated);
    FrameSchedule schedule;
    schedule.fps = plan.fps;
    schedule.t0 = sim.time();
    schedule.end = std::min<long>(long(snapshots.size()), o.frames.value_or(long(snapshots.size())));
    RenderInfo info(out, drawer, plan, schedule, sim);
    std::unique_ptr<GoldenCheck> golden;
    if (!o.compareDir.empty())
        golden = std::make_unique<GoldenCheck>(o.compareDir, out, o.tolerance, o.updateGolden);
    RenderTimings timings;
    RenderProgress progress(o.run.quiet, schedule);
    long k = 0;
    const double loopStart = wallSeconds();
    for (; k < schedule.end && !interrupted(); ++k) {
        if (k > 0) load(snapshots[size_t(k)]);
        // The camera at the snapshot's time.
        renderFrame(k, sim.time(), views, sim, schedule.fps, drawer, golden.get(), timings, progress);
    }
    const bool stopped = k < schedule.end;
    finishSinks(views);
    timings.setThroughput(k, wallSeconds() - loopStart);
    progress.endLine();
    info.finish(stopped ? "interrupted" : "completed", k, drawer, *views.front().sink, golden.get(), timings);
    if (o.timing && !timings.empty()) timings.print(k, plan.width, plan.height, sim, drawer);
    if (!o.run.quiet)
        std::fprintf(stderr, "rendered %ld snapshots of %s (%dx%d, %s) -> %s\n", k, o.fromDir.c_str(),
                     plan.width, plan.height, enumName(drawer.field()), outputsText(views, out, plan).c_str());
    if (stopped) return kInterruptedExit;
    if (golden && golden->differing()) return 4;
    return 0;
}

int renderCommand(const RenderOptions& o) {
    if (!o.fromDir.empty()) return renderFromRun(o);
    // Everything that can fail on input fails before an output exists.
    const SceneDesc scene = loadScene(o.run.scenePath, o.run.overrides);
    const std::string out = Runner::outDirFor(o.run, scene);
    const RenderPlan plan = planRender(o, scene, out);
    FrameDrawer drawer(o, scene, plan.width, plan.height);
    std::vector<RenderView> views = renderViews(scene, out, plan);
    if (plan.framesToRemove) clearEarlierFrames(out);
    Runner runner(runOptionsFor(o, plan.fps), scene);  // the scene loaded above (once)
    Simulation& sim = runner.simulation();
    drawer.attach(sim);
    const FrameSchedule schedule = FrameSchedule::make(o, plan, scene, sim.time());
    RenderInfo info(out, drawer, plan, schedule, sim);  // render.json, now and at the end
    std::unique_ptr<GoldenCheck> golden;
    if (!o.compareDir.empty())
        golden = std::make_unique<GoldenCheck>(o.compareDir, out, o.tolerance, o.updateGolden);
    RenderTimings timings;
    RenderProgress progress(o.run.quiet, schedule);

    long k = schedule.first;
    int exitCode = 0;
    const double loopStart = wallSeconds();
    try {
        for (Advance a = Advance::Due; !schedule.done(k) && a == Advance::Due;) {
            a = advanceTo(runner, schedule, schedule.due(k));
            if (a == Advance::Interrupted) {
                progress.endLine();
                std::fprintf(
                    stderr,
                    "orilla render: interrupted at t = %.6g s; the %ld frames%s so far are kept in %s; "
                    "continue with --resume %s\n",
                    sim.time(), k, views.front().sink->hasVideo() ? " and the video" : "", out.c_str(),
                    out.c_str());
                runner.markInterrupted();
                exitCode = kInterruptedExit;
                break;
            }
            // The camera at the time of the state the frame shows (the first at or after the frame's
            // time), as `render --from` draws a snapshot: the same frames from a run's snapshots.
            renderFrame(k, sim.time(), views, sim, schedule.fps, drawer, golden.get(), timings, progress);
            ++k;
        }
    } catch (const DivergenceError& e) {
        progress.endLine();
        std::fprintf(stderr, "orilla render: %s: %s\n", o.run.scenePath.c_str(), e.what());
        std::fprintf(stderr, "orilla render: %ld frames written; the last good snapshot is kept in %s/snapshots\n",
                     k, out.c_str());
        runner.markDiverged(e.what());
        exitCode = 3;
    }
    if (exitCode == 0) runner.finish();
    if (sim.backend() == Backend::Cuda && !drawer.renderer().usesInterop())
        std::fprintf(stderr,
                     "orilla render: note: no CUDA-GL interop (%s): particles went through the host\n",
                     drawer.renderer().interopNote().c_str());
    finishSinks(views);
    timings.setThroughput(k - schedule.first, wallSeconds() - loopStart);
    if (exitCode != kInterruptedExit) progress.show(k, sim, true);
    progress.endLine();
    info.finish(exitCode == 0   ? "completed"
                : exitCode == 3 ? "diverged"
                                : "interrupted",
                k, drawer, *views.front().sink, golden.get(), timings);
    if (o.timing && !timings.empty()) timings.print(k - schedule.first, plan.width, plan.height, sim, drawer);
    if (!o.run.quiet)
        std::fprintf(stderr, "rendered %ld frames (%dx%d, %s) in %.1f s -> %s\n", k - schedule.first,
                     plan.width, plan.height, enumName(drawer.field()), progress.elapsed(),
                     outputsText(views, out, plan).c_str());
    if (exitCode) return exitCode;
    if (golden && golden->differing()) {
        std::fprintf(stderr, "orilla render: %ld of %ld frames differ from %s (see %s/compare)\n",
                     golden->differing(), golden->compared(), o.compareDir.c_str(), out.c_str());
        return 4;
    }
    return 0;
}

}  // namespace orilla::app

#include "app/render_command.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <map>

#include "app/golden.h"
#include "app/interrupt.h"
#include "app/progress.h"
#include "app/render_output.h"
#include "app/render_support.h"
#include "app/runner.h"
#include "app/text.h"
#include "render/camera.h"
#include "render/egl_context.h"
#include "render/overlay.h"
#include "render/renderer.h"
#include "render/video_writer.h"
#include "sim/core/error.h"
#include "sim/core/file_io.h"
#include "sim/core/memory.h"
#include "sim/params.h"
#include "sim/scene_loader.h"

namespace fs = std::filesystem;

namespace orilla::app {

namespace {

render::OverlayRows overlayRows(const Simulation& sim, const std::string& gl) {
    const StepStats& s = sim.stats();
    const SceneDesc& sc = sim.scene();
    const BoundaryMethodParams& b = sc.boundary;
    render::OverlayRows rows = {
        {"time", fmt("%.4f s", sim.time())},
        {"step", std::to_string(sim.stepIndex())},
        {"particles", std::to_string(sim.fluidCount()) + " fluid + " +
                          std::to_string(sim.boundaryCount()) + " boundary"},
        {"ms/step", fmt("%.2f", s.msStep)},
        {"density error", fmt("mean %.3f%%", 100 * s.densityErrorMean) +
                              fmt(", max %.3f%%", 100 * s.densityErrorMax)},
        {"solver", enumName(sc.solver.type) +
                       (sc.solver.type == SolverType::Pcisph
                            ? fmt(" (eta %.3g)", sc.solver.eta) + " iter " + std::to_string(s.iterations)
                            : "")},
        {"boundary", std::string(sim.boundaryModelName()) + ", " + enumName(b.reading)},
        {"  spacing", fmt("%.3g R_f", b.spacing)},
        {"  radius", fmt("%.3g R_f", b.radiusFactor)},
        {"  offset", fmt("%.3g R_f", sim.derived().boundarySampleOffset /
                                         std::max(1e-12f, sim.derived().particleRadius))},
    };
    // The active method's parameters that differ from its reading's defaults, from the parameter
    // table (every method alike; all of Perea-Cordero's switches would cover the picture).
    SceneDesc defaults;
    if (b.reading == Reading::PaperLiteral) applyPaperLiteralReading(defaults.boundary);
    const std::string prefix = std::string("boundary.") + enumName(b.method) + ".";
    bool any = false;
    for (const ParamInfo& p : sceneParamTable().entries) {
        if (p.key.rfind(prefix, 0) != 0) continue;
        const Json v = p.get(&sc);
        if (v == p.get(&defaults)) continue;
        rows.push_back({"  " + p.key.substr(prefix.size()), v.is_string() ? v.get<std::string>() : v.dump()});
        any = true;
    }
    if (!any) rows.push_back({"  switches", "the reading's defaults"});
    rows.push_back({"device", deviceDescription(sim.backend())});
    rows.push_back({"GL", gl.substr(0, gl.find(" (OpenGL"))});
    return rows;
}

double median(std::vector<double> v) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

}  // namespace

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
        } else {
            return false;
        }
        return true;
    });
    if (o.frames && (o.run.time || o.run.steps))
        throw UsageError("--frames excludes --time and --steps");
    if (o.updateGolden && o.compareDir.empty())
        throw UsageError("--update-golden: needs --compare DIR (the folder of golden frames to write)");
    if (!o.compareDir.empty() && !o.updateGolden && !fs::is_directory(o.compareDir))
        throw Error("--compare " + o.compareDir + ": not a folder of golden frames");
    return o;
}

// [SECTION] the frame loop --------------------------------------------------------------------

int renderCommand(const RenderOptions& o) {
    // A reader of the output that went away (Ctrl-C on `orilla render ... | tee log` ends tee too)
    // makes a write fail instead of ending the process before the video is finished.
    std::signal(SIGPIPE, SIG_IGN);
    // Everything that can fail on input fails before an output exists.
    const SceneDesc scene = loadScene(o.run.scenePath, o.run.overrides);
    const ColorField field = o.color ? render::parseColorField(*o.color) : scene.output.color;
    const std::string out = Runner::outDirFor(o.run, scene);
    const RenderPlan plan = planRender(o, scene, out);
    const int width = plan.width, height = plan.height, fps = plan.fps;
    render::EglContext gl;
    const int ss = o.supersample;
    render::Renderer renderer(width * ss, height * ss);  // shaders compile before any output exists
    FrameSink sink(out, plan);  // the video opens (and, continuing, takes the earlier frames)
    if (plan.framesToRemove) clearEarlierFrames(out);

    RunOptions runOpt = o.run;
    runOpt.quiet = true;    // the render loop prints its own progress
    runOpt.steps.reset();   // the loop below decides when to stop
    runOpt.time = 1e300;
    runOpt.exports.fps = fps;  // --export: this render's frame times
    Runner runner(runOpt, scene);  // the scene loaded above (once)
    Simulation& sim = runner.simulation();

    uploadBoundary(renderer, sim);
    const render::Camera camera = render::Camera::orbit(scene.camera, float(width) / height);
    // Text and the colour bar scale with the framebuffer's height: supersampling keeps the layout
    // (up to the rounding of the text scale).
    const Range def = defaultRange(field, sim);
    render::FrameStyle style;
    style.field = field;
    style.rangeMin = o.rangeMin.value_or(def.lo);
    style.rangeMax = o.rangeMax.value_or(def.hi);
    style.surface = o.surface;
    style.colorBar = o.colorBar && !o.surface;  // the surface shows no field
    style.barTitle = std::string(enumName(field)) + " [" + render::colorFieldUnit(field) + "]";
    if (field == ColorField::Boundary && !sim.fluidView().wallFlags) {
        // The boundary-interaction flag is the restricting model's (perea_cordero); Akinci's
        // wall acts through forces and flags nothing.
        style.uniformFluid = true;
        style.barTitle = std::string("boundary flag: not provided by ") + sim.boundaryModelName();
        std::fprintf(stderr, "orilla render: --color boundary: %s has no per-particle interaction "
                             "flag; fluid drawn in one colour\n", sim.boundaryModelName());
    }
    std::unique_ptr<render::Overlay> imgui;
    if (o.overlay && render::Overlay::available())
        imgui = std::make_unique<render::Overlay>(std::max(1, int(std::lround(height * ss / 540.0))));
    else if (o.overlay)
        std::fprintf(stderr, "orilla render: built without Dear ImGui: the overlay is plain text\n");

    // Frame k shows the first state at or after t0 + k/fps. A fresh render starts at the current
    // state; one that continues keeps the earlier render's t0 (a render.json without one: the
    // snapshot holds the state of its last frame).
    long k = plan.firstFrame;
    const double t0 = plan.t0 ? *plan.t0 : plan.continuing ? sim.time() - double(k - 1) / fps : sim.time();
    // Which frames: --frames N more, else every 1/fps up to --time / the scene's duration, or up
    // to --steps (absolute, as in `orilla run`) plus the final state. endFrame: one past the last.
    long endFrame = -1;
    if (o.frames)
        endFrame = k + *o.frames;
    else if (!o.run.steps) {
        const double end = o.run.time.value_or(scene.time.duration);
        endFrame = std::max(plan.continuing ? k : 1l, long(std::floor((end - t0) * fps + 1e-6)) + 1);
    }
    Json info;
    info["gl"] = gl.description();
    info["size"] = {width, height};
    info["fps"] = fps;
    info["t0"] = t0;
    info["first_frame"] = k;
    info["frames"] = k;
    info["color"] = enumName(field);
    info["range"] = {style.rangeMin, style.rangeMax};
    info["fluid_particles"] = sim.fluidCount();
    info["boundary_particles"] = sim.boundaryCount();
    if (!plan.video.empty()) info["video"] = {{"file", plan.video}, {"codec", sink.videoNote()}};
    info["status"] = "rendering";
    writeRenderInfo(out, info);  // a render killed outright still says how to continue it

    ProgressLine line;
    const bool tty = line.tty();
    long lastShown = -1;
    std::map<std::string, std::vector<double>> timings;
    std::unique_ptr<GoldenCheck> golden;
    if (!o.compareDir.empty())
        golden = std::make_unique<GoldenCheck>(o.compareDir, out, o.tolerance, o.updateGolden);
    int exitCode = 0;
    std::string status = "completed";

    auto renderFrame = [&](long k) {
        const double f0 = wallSeconds();
        renderer.setFluid(sim.backend(), sim.fluidView(), field, scene.fluid.restDensity,
                          sim.derived().particleRadius);
        if (o.overlay && !imgui) {
            style.textLines.clear();
            for (const auto& [key, value] : overlayRows(sim, gl.description()))
                style.textLines.push_back(key + ": " + value);
        }
        renderer.draw(camera, style);
        if (imgui) imgui->draw(width * ss, height * ss, 1.f / fps, "orilla " + scene.name, overlayRows(sim, gl.description()));
        const render::Image img = render::downsample(renderer.readColor(), ss);
        const double w0 = wallSeconds();
        sink.write(k, img);
        const render::FrameTimings& t = renderer.timings();
        timings["pack_ms"].push_back(t.packMs);
        timings["map_ms"].push_back(t.mapMs);
        timings["unmap_ms"].push_back(t.unmapMs);
        timings["upload_ms"].push_back(t.uploadMs);
        timings["impostor_gpu_ms"].push_back(t.impostorMs);
        timings["readback_ms"].push_back(t.readbackMs);
        timings["encode_ms"].push_back((wallSeconds() - w0) * 1e3);
        timings["frame_ms"].push_back((wallSeconds() - f0) * 1e3);
        if (golden) {
            std::string why;
            const bool ok = golden->check(frameName(k), img, why);
            std::fprintf(stderr, "%scompare %s: %s: %s\n", tty && !o.run.quiet ? "\r" : "",
                         frameName(k).c_str(),
                         golden->updating() ? "updated"
                         : ok               ? "ok"
                                            : "DIFFERS",
                         why.c_str());
        }
    };
    const long first = k;
    auto progress = [&](long k, bool force) {
        if (o.run.quiet || (force && lastShown == k) || !line.due(force)) return;
        lastShown = k;
        const double fraction =
            std::clamp(endFrame > 0 ? double(k - first) / std::max(1l, endFrame - first)
                                    : double(sim.stepIndex()) / std::max(1l, *o.run.steps),
                       1e-9, 1.0);
        const int bar = 24, filled = int(fraction * bar);
        std::string b(filled, '#');
        b += std::string(bar - filled, '.');
        std::fprintf(stderr, "%s[%s] %3.0f%%  frame %ld%s  t %.3f s  step %ld  ETA %s%s", tty ? "\r" : "",
                     b.c_str(), 100 * fraction, k,
                     endFrame > 0 ? ("/" + std::to_string(endFrame)).c_str() : "", sim.time(),
                     sim.stepIndex(), line.remaining(fraction).c_str(), tty ? "  " : "\n");
    };

    try {
        for (;;) {
            if (endFrame >= 0 && k >= endFrame) break;
            const double due = t0 + double(k) / fps;
            bool stepsDone = false;
            while (sim.time() < due - 1e-9 && !interrupted()) {
                if (o.run.steps && sim.stepIndex() >= *o.run.steps) {
                    stepsDone = true;
                    break;
                }
                runner.advance();
            }
            if (interrupted()) {
                // The frames so far stay, the video is finished below so that it plays.
                if (tty && !o.run.quiet) std::fprintf(stderr, "\n");
                std::fprintf(
                    stderr,
                    "orilla render: interrupted at t = %.6g s; the %ld frames%s so far are kept in %s; "
                    "continue with --resume %s\n",
                    sim.time(), k, sink.hasVideo() ? " and the video" : "", out.c_str(), out.c_str());
                runner.markInterrupted();
                exitCode = kInterruptedExit;
                status = "interrupted";
                break;
            }
            renderFrame(k++);
            progress(k, false);
            if (stepsDone) break;
        }
    } catch (const DivergenceError& e) {
        if (tty && !o.run.quiet) std::fprintf(stderr, "\n");
        std::fprintf(stderr, "orilla render: %s: %s\n", o.run.scenePath.c_str(), e.what());
        std::fprintf(stderr, "orilla render: %ld frames written; the last good snapshot is kept in %s/snapshots\n",
                     k, out.c_str());
        runner.markDiverged(e.what());
        exitCode = 3;
        status = "diverged";
    }
    if (exitCode == 0) runner.finish();
    if (sim.backend() == Backend::Cuda && !renderer.usesInterop())
        std::fprintf(stderr, "orilla render: note: no CUDA-GL interop (%s): particles went through the host\n",
                     renderer.interopNote().c_str());
    sink.finish();
    if (exitCode != kInterruptedExit) progress(k, true);
    if (tty && !o.run.quiet) std::fprintf(stderr, "\n");

    info["interop"] = renderer.usesInterop();
    if (!renderer.interopNote().empty()) info["interop_note"] = renderer.interopNote();
    info["frames"] = k;
    info["status"] = status;
    if (!plan.video.empty())
        info["video"] = {{"file", plan.video}, {"codec", sink.videoNote()}, {"frames", sink.videoFrames()}};
    if (golden) info["compare"] = golden->report();
    for (const auto& [name, v] : timings) info["median"][name] = median(v);
    writeRenderInfo(out, info);
    if (o.timing && !timings.empty()) {
        std::printf("timings over %ld frames (%d x %d, %d fluid particles, %s, interop %s):\n", k - first,
                    width, height, sim.fluidCount(), gl.description().c_str(),
                    renderer.usesInterop() ? "on" : "off");
        for (const auto& [name, v] : timings) {
            // The first frame carries shader compilation and first-touch costs.
            std::vector<double> warm(v.begin() + (v.size() > 1 ? 1 : 0), v.end());
            std::printf("  %-16s median %9.4f  min %9.4f\n", name.c_str(), median(warm),
                        *std::min_element(warm.begin(), warm.end()));
        }
    }
    if (!o.run.quiet)
        std::fprintf(stderr, "rendered %ld frames (%dx%d, %s) in %.1f s -> %s/frames%s%s\n", k - first, width,
                     height, enumName(field), line.elapsed(), out.c_str(), sink.hasVideo() ? " and " : "",
                     sink.hasVideo() ? plan.video.c_str() : "");
    if (exitCode) return exitCode;
    if (golden && golden->differing()) {
        std::fprintf(stderr, "orilla render: %ld of %ld frames differ from %s (see %s/compare)\n",
                     golden->differing(), golden->compared(), o.compareDir.c_str(), out.c_str());
        return 4;
    }
    return 0;
}

}  // namespace orilla::app

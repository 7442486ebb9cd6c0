#include "app/render_output.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "app/cli.h"
#include "app/render_command.h"
#include "sim/core/error.h"
#include "sim/core/file_io.h"

namespace fs = std::filesystem;

namespace orilla::app {

namespace {

// The indices of OUT/frames/frame_NNNNNN.png.
std::set<long> framesOnDisk(const fs::path& framesDir) {
    std::set<long> frames;
    if (!fs::is_directory(framesDir)) return frames;
    for (const auto& e : fs::directory_iterator(framesDir)) {
        const std::string name = e.path().filename().string();
        long k = -1;
        char tail = 0;
        if (std::sscanf(name.c_str(), "frame_%ld.pn%c", &k, &tail) == 2 && tail == 'g' &&
            name == frameName(k))
            frames.insert(k);
    }
    return frames;
}

Json readJson(const fs::path& path) {
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    try {
        return Json::parse(text.str());
    } catch (const std::exception& e) {
        throw Error(path.string() + ": not JSON (" + e.what() + ")");
    }
}

}  // namespace

std::string frameName(long k) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "frame_%06ld.png", k);
    return buf;
}

RenderPlan planRender(const RenderOptions& o, const SceneDesc& scene, const std::string& outDir) {
    RenderPlan plan;
    const fs::path out(outDir), framesDir = out / "frames", infoPath = out / "render.json";
    const std::set<long> frames = framesOnDisk(framesDir);
    const bool sameFolder = !o.run.resumeDir.empty() && fs::exists(out) && fs::exists(o.run.resumeDir) &&
                            fs::equivalent(out, fs::path(o.run.resumeDir));
    plan.continuing = sameFolder && !o.overwrite && !frames.empty() && fs::exists(infoPath);
    Json previous;
    if (plan.continuing) previous = readJson(infoPath);

    // Continuing, the size, the rate and the video are the earlier render's unless given (and a
    // different size or rate would mix two animations in one numbering).
    auto setting = [&](const std::optional<int>& given, const char* flag, int earlier, int scene) {
        if (!plan.continuing) return given.value_or(scene);
        if (given && *given != earlier)
            throw UsageError(std::string(flag) + ": the render in " + outDir +
                             " that --resume continues is at " + std::to_string(earlier) +
                             " (render.json); --overwrite starts it over");
        return earlier;
    };
    auto earlier = [&](const char* key, size_t i, int fallback) {
        const Json& v = previous.contains(key) ? previous[key] : Json();
        if (v.is_array() && v.size() > i && v[i].is_number_integer()) return v[i].get<int>();
        if (v.is_number_integer()) return v.get<int>();
        return fallback;
    };
    plan.width = setting(o.width, "--size", earlier("size", 0, scene.output.width), scene.output.width);
    plan.height = setting(o.height, "--size", earlier("size", 1, scene.output.height), scene.output.height);
    plan.fps = setting(o.fps, "--fps", earlier("fps", 0, scene.output.fps), scene.output.fps);
    plan.video = o.video;
    // As many PNG encoders as cores by default (zlib is a frame's largest cost on the CPU).
    plan.encodeThreads =
        o.encodeThreads.value_or(int(std::clamp(std::thread::hardware_concurrency(), 1u, 8u)));
    if (plan.continuing && plan.video.empty() && previous.contains("video") &&
        previous["video"].contains("file"))
        plan.video = previous["video"]["file"].get<std::string>();

    if (plan.continuing) {
        // Frames 0..k-1 on disk; a gap would leave a hole in the numbering.
        long k = 0;
        while (frames.count(k)) ++k;
        if (k != long(frames.size()))
            throw UsageError("--resume " + o.run.resumeDir + ": " + (framesDir / frameName(k)).string() +
                             " is missing (frames after it exist); --overwrite starts the render over");
        plan.firstFrame = k;
        if (previous.contains("t0") && previous["t0"].is_number()) plan.t0 = previous["t0"].get<double>();
    } else if (!frames.empty()) {
        if (!o.overwrite)
            throw UsageError(framesDir.string() + " holds " + std::to_string(frames.size()) +
                             " frames of an earlier render: --resume " + outDir +
                             " continues it, --overwrite replaces it, --out DIR renders elsewhere");
        plan.framesToRemove = long(frames.size());
    }
    if (!plan.continuing && !plan.video.empty() && fs::exists(plan.video) && !o.overwrite)
        throw UsageError("--video " + plan.video + ": the file exists; --overwrite replaces it");
    return plan;
}

void clearEarlierFrames(const std::string& outDir) {
    const fs::path framesDir = fs::path(outDir) / "frames";
    for (long k : framesOnDisk(framesDir)) fs::remove(framesDir / frameName(k));
    fs::remove_all(fs::path(outDir) / "compare");
}

FrameSink::FrameSink(const std::string& outDir, const RenderPlan& plan)
    : m_framesDir((fs::path(outDir) / "frames").string()) {
    openVideo(plan);
    fs::create_directories(m_framesDir);
    // A frame or two queued for each encoder.
    if (plan.encodeThreads > 0)
        m_encoder =
            std::make_unique<render::FrameEncoder>(plan.encodeThreads, m_video.get(), plan.encodeThreads + 2);
}

void FrameSink::openVideo(const RenderPlan& plan) {
    if (plan.video.empty()) return;
    if (!render::VideoWriter::available()) {
        m_videoNote = "not written: built without FFmpeg's libraries";
        std::fprintf(stderr,
                     "orilla render: --video %s: this orilla was built without FFmpeg's "
                     "libraries (libavcodec-dev libavformat-dev libswscale-dev): frames only\n",
                     plan.video.c_str());
        return;
    }
    m_video = std::make_unique<render::VideoWriter>(plan.video, plan.width, plan.height, plan.fps);
    m_videoNote = m_video->codec();
    if (m_videoNote.rfind("libx264", 0) != 0)
        std::fprintf(stderr, "orilla render: note: %s\n", m_videoNote.c_str());
    // The frames of the render this one continues: the video goes on from frame 0 (the PNG
    // frames are lossless, so the result is the video an uninterrupted render makes).
    for (long k = 0; k < plan.firstFrame; ++k) {
        const render::Image img = render::readPng((fs::path(m_framesDir) / frameName(k)).string());
        if (img.width != plan.width || img.height != plan.height)
            throw Error((fs::path(m_framesDir) / frameName(k)).string() + ": " + std::to_string(img.width) +
                        "x" + std::to_string(img.height) + ", the render is " + std::to_string(plan.width) +
                        "x" + std::to_string(plan.height));
        m_video->add(img);
    }
}

FrameSink::~FrameSink() = default;

void FrameSink::write(long k, render::Image img) {
    const std::string path = (fs::path(m_framesDir) / frameName(k)).string();
    if (m_encoder) {
        m_encoder->submit(path, std::make_shared<const render::Image>(std::move(img)));
    } else {
        render::writePng(path, img);
        if (m_video) m_video->add(img);
    }
}

void FrameSink::finish() {
    if (m_finished) return;
    m_finished = true;
    if (m_encoder) m_encoder->finish();
    if (!m_video) return;
    if (m_video->frames() > 0) {
        m_video->finish();
    } else {
        m_videoNote = "not written: no frame was rendered";
        m_video.reset();  // an unfinished writer removes its temporary file
    }
}

void writeRenderInfo(const std::string& outDir, const Json& info) {
    writeFileAtomic((fs::path(outDir) / "render.json").string(), info.dump(2) + "\n");
}

}  // namespace orilla::app

// `orilla render SCENE`: simulate like `orilla run` (same options, same outputs) and render frames
// at a fixed rate into DIR/frames (PNG), optionally an MP4, optionally compared with golden frames.
// Thin wiring: the frame loop over app::Runner and render::Renderer.
#pragma once

#include <optional>
#include <string>

#include "app/cli.h"
#include "render/image.h"

namespace orilla::app {

struct RenderOptions {
    RunOptions run;
    std::optional<long> frames;
    std::optional<int> fps, width, height;  // default: the scene's output section
    std::optional<std::string> color;       // default: output.color
    std::optional<float> rangeMin, rangeMax;
    bool overlay = false;
    bool colorBar = true;
    bool surface = false;  // screen-space fluid surface
    int supersample = 1;   // render at N x the size, box-filter down (anti-aliasing)
    std::string video;       // FILE.mp4
    std::string compareDir;  // golden frames
    render::Tolerance tolerance;
    bool updateGolden = false;  // write the frames into compareDir instead of comparing
    bool overwrite = false;     // replace the frames (and the video) of an earlier render
    bool timing = false;
    std::optional<int> encodeThreads;  // PNG encoder threads; 0: on the render thread
    std::string fromDir;               // --from RUN_DIR: render its snapshots (one a frame), no simulation
};

// Parses `orilla render` arguments from argv[2...]; throws Error naming the flag.
RenderOptions parseRenderOptions(int argc, char** argv);
// Exit codes: 0 done, 1 error, 2 usage (also: frames of an earlier render in the way), 3 the
// simulation diverged, 4 frames differ from the golden ones, 130 interrupted.
int renderCommand(const RenderOptions& options);

}  // namespace orilla::app

// MP4 output through FFmpeg's libraries (libavformat + libavcodec + libswscale) when the build found
// them: H.264 (libx264, yuv420p, CRF 20) or, where libavcodec has no H.264 encoder, MPEG-4 part 2
// with a note. Written to a temporary file and renamed on finish(): a crash leaves no damaged MP4.
// The index is at the start of the file (faststart) and every frame lasts 1/fps, the last one too.
#pragma once

#include <memory>
#include <string>

#include "render/image.h"

namespace orilla::render {

class VideoWriter {
public:
    static bool available();  // built with FFmpeg
    VideoWriter(const std::string& path, int width, int height, int fps);  // throws Error
    ~VideoWriter();
    VideoWriter(const VideoWriter&) = delete;
    VideoWriter& operator=(const VideoWriter&) = delete;

    void add(const Image& frame);
    void finish();
    const std::string& codec() const { return m_codec; }  // "libx264 (H.264)" or "mpeg4 (...)"
    long frames() const { return m_frames; }              // added so far

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
    std::string m_codec;
    long m_frames = 0;
};

}  // namespace orilla::render

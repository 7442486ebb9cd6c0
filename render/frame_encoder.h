// Frames encoded off the render path: PNG files on worker threads (any order, each written
// atomically by render::writePng) and the video on a thread of its own (in submission order), fed
// through a bounded queue so that a render faster than its encoders waits instead of growing
// without bound. The bytes are those of encoding on the render thread: the same encoder on the
// same pixels.
#pragma once

#include <condition_variable>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "render/image.h"
#include "render/video_writer.h"

namespace orilla::render {

class FrameEncoder {
public:
    // `video` (may be null) is fed in order and must outlive the encoder; `depth` frames at most
    // wait in the queue.
    FrameEncoder(int pngWorkers, VideoWriter* video, int depth);
    ~FrameEncoder();  // waits for the frames submitted (errors are dropped: call finish())
    FrameEncoder(const FrameEncoder&) = delete;
    FrameEncoder& operator=(const FrameEncoder&) = delete;

    // Queues `frame` for `pngPath` and the video; blocks while the queue is full. Throws the
    // first error an encoder met.
    void submit(std::string pngPath, std::shared_ptr<const Image> frame);
    // Waits until every submitted frame is written; throws the first error an encoder met.
    void finish();

private:
    struct Job {
        std::string path;
        std::shared_ptr<const Image> frame;
    };
    void pngLoop();
    void videoLoop();
    void fail(std::exception_ptr e);
    void rethrow();

    VideoWriter* m_video;
    size_t m_depth;
    std::mutex m_mutex;
    std::condition_variable m_changed;
    std::deque<Job> m_png;
    std::deque<std::shared_ptr<const Image>> m_videoFrames;
    int m_busy = 0;  // jobs taken but not done
    bool m_stop = false;
    std::exception_ptr m_error;
    std::vector<std::thread> m_threads;
};

}  // namespace orilla::render

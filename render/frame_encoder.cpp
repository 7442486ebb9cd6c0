#include "render/frame_encoder.h"

#include <algorithm>

namespace orilla::render {

FrameEncoder::FrameEncoder(int pngWorkers, VideoWriter* video, int depth)
    : m_video(video), m_depth(size_t(std::max(1, depth))) {
    for (int i = 0; i < std::max(1, pngWorkers); ++i) m_threads.emplace_back(&FrameEncoder::pngLoop, this);
    if (m_video) m_threads.emplace_back(&FrameEncoder::videoLoop, this);
}

FrameEncoder::~FrameEncoder() {
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        m_stop = true;  // the loops empty their queues first
    }
    m_changed.notify_all();
    for (std::thread& t : m_threads) t.join();
}

void FrameEncoder::rethrow() {
    if (m_error) std::rethrow_exception(m_error);
}

void FrameEncoder::fail(std::exception_ptr e) {
    std::lock_guard<std::mutex> lock(m_mutex);
    if (!m_error) m_error = e;
}

void FrameEncoder::submit(std::string pngPath, std::shared_ptr<const Image> frame) {
    std::unique_lock<std::mutex> lock(m_mutex);
    m_changed.wait(lock,
                   [&] { return m_error || (m_png.size() < m_depth && m_videoFrames.size() < m_depth); });
    rethrow();
    m_png.push_back({std::move(pngPath), frame});
    if (m_video) m_videoFrames.push_back(std::move(frame));
    lock.unlock();
    m_changed.notify_all();
}

void FrameEncoder::finish() {
    std::unique_lock<std::mutex> lock(m_mutex);
    m_changed.wait(lock, [&] { return m_png.empty() && m_videoFrames.empty() && m_busy == 0; });
    rethrow();
}

void FrameEncoder::pngLoop() {
    for (;;) {
        std::unique_lock<std::mutex> lock(m_mutex);
        m_changed.wait(lock, [&] { return !m_png.empty() || m_stop; });
        if (m_png.empty()) return;
        const Job job = std::move(m_png.front());
        m_png.pop_front();
        ++m_busy;
        lock.unlock();
        m_changed.notify_all();  // room in the queue
        try {
            writePng(job.path, *job.frame);
        } catch (...) {
            fail(std::current_exception());
        }
        lock.lock();
        --m_busy;
        lock.unlock();
        m_changed.notify_all();
    }
}

void FrameEncoder::videoLoop() {
    for (;;) {
        std::unique_lock<std::mutex> lock(m_mutex);
        m_changed.wait(lock, [&] { return !m_videoFrames.empty() || m_stop; });
        if (m_videoFrames.empty()) return;
        // Taken off the queue only once encoded: the frames stay in order and finish() waits for it.
        const std::shared_ptr<const Image> frame = m_videoFrames.front();
        ++m_busy;
        lock.unlock();
        try {
            m_video->add(*frame);
        } catch (...) {
            fail(std::current_exception());
        }
        lock.lock();
        m_videoFrames.pop_front();
        --m_busy;
        lock.unlock();
        m_changed.notify_all();
    }
}

}  // namespace orilla::render

#include "tests/support/video_probe.h"

#include <cstdint>
#include <fstream>

#if defined(ORILLA_TEST_WITH_VIDEO)
extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
}
#endif

namespace orilla::test {

namespace {

// ISO base media file format: a box is a 32-bit big-endian size (1: a 64-bit size follows) and a
// four-character type.
bool moovBeforeMdat(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    while (in) {
        unsigned char head[8];
        if (!in.read(reinterpret_cast<char*>(head), 8)) return false;
        uint64_t size =
            (uint64_t(head[0]) << 24) | (uint64_t(head[1]) << 16) | (uint64_t(head[2]) << 8) | head[3];
        const std::string type(reinterpret_cast<char*>(head + 4), 4);
        uint64_t header = 8;
        if (size == 1) {
            unsigned char big[8];
            if (!in.read(reinterpret_cast<char*>(big), 8)) return false;
            size = 0;
            for (unsigned char b : big) size = (size << 8) | b;
            header = 16;
        }
        if (type == "moov") return true;
        if (type == "mdat" || size < header) return false;
        in.seekg(std::streamoff(size - header), std::ios::cur);
    }
    return false;
}

}  // namespace

VideoProbe probeVideo(const std::string& path) {
    VideoProbe p;
#if defined(ORILLA_TEST_WITH_VIDEO)
    p.available = true;
    p.indexFirst = moovBeforeMdat(path);
    AVFormatContext* fmt = nullptr;
    if (avformat_open_input(&fmt, path.c_str(), nullptr, nullptr) < 0) {
        p.error = "cannot open";
        return p;
    }
    AVCodecContext* dec = nullptr;
    AVPacket* packet = av_packet_alloc();
    AVFrame* frame = av_frame_alloc();
    const AVCodec* codec = nullptr;
    const int s = avformat_find_stream_info(fmt, nullptr) < 0
                      ? -1
                      : av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
    if (s < 0 || !codec) {
        p.error = "no video stream";
    } else {
        const AVStream* st = fmt->streams[s];
        p.seconds = st->duration * av_q2d(st->time_base);
        p.width = st->codecpar->width;
        p.height = st->codecpar->height;
        dec = avcodec_alloc_context3(codec);
        avcodec_parameters_to_context(dec, st->codecpar);
        if (avcodec_open2(dec, codec, nullptr) < 0) p.error = "cannot open the decoder";
        auto receive = [&] {
            while (avcodec_receive_frame(dec, frame) >= 0) ++p.decodedFrames;
        };
        while (p.error.empty() && av_read_frame(fmt, packet) >= 0) {
            if (packet->stream_index == s) {
                if (avcodec_send_packet(dec, packet) < 0) p.error = "a packet does not decode";
                receive();
            }
            av_packet_unref(packet);
        }
        if (p.error.empty()) {
            avcodec_send_packet(dec, nullptr);  // drain the decoder's delayed frames
            receive();
        }
    }
    av_frame_free(&frame);
    av_packet_free(&packet);
    avcodec_free_context(&dec);
    avformat_close_input(&fmt);
#else
    (void)path;
    p.error = "the tests were built without FFmpeg's libraries";
#endif
    return p;
}

}  // namespace orilla::test

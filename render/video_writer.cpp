#include "render/video_writer.h"

#include <cstdio>
#include <filesystem>

#include "sim/core/error.h"

#if defined(ORILLA_WITH_VIDEO)
extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}
#endif

namespace orilla::render {

#if defined(ORILLA_WITH_VIDEO)

namespace {
std::string averr(int e) {
    char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
    av_strerror(e, buf, sizeof(buf));
    return buf;
}
}  // namespace

struct VideoWriter::Impl {
    std::string path, tmp;
    AVFormatContext* fmt = nullptr;
    AVCodecContext* enc = nullptr;
    AVStream* stream = nullptr;
    AVFrame* frame = nullptr;
    AVPacket* packet = nullptr;
    SwsContext* sws = nullptr;
    int64_t index = 0;
    bool finished = false;

    ~Impl() {
        if (sws) sws_freeContext(sws);
        if (frame) av_frame_free(&frame);
        if (packet) av_packet_free(&packet);
        if (enc) avcodec_free_context(&enc);
        if (fmt) {
            if (fmt->pb) avio_closep(&fmt->pb);
            avformat_free_context(fmt);
        }
        if (!finished && !tmp.empty()) std::filesystem::remove(tmp);
    }

    void drain(AVFrame* f) {
        int e = avcodec_send_frame(enc, f);
        if (e < 0) throw Error(path + ": encoding failed (" + averr(e) + ")");
        while ((e = avcodec_receive_packet(enc, packet)) >= 0) {
            // Every frame lasts 1/fps (the encoder's time base): without it the muxer gives the
            // last sample no duration and the video ends one frame early.
            if (packet->duration <= 0) packet->duration = 1;
            av_packet_rescale_ts(packet, enc->time_base, stream->time_base);
            packet->stream_index = stream->index;
            e = av_interleaved_write_frame(fmt, packet);
            if (e < 0) throw Error(path + ": cannot write (" + averr(e) + ")");
        }
        if (e != AVERROR(EAGAIN) && e != AVERROR_EOF)
            throw Error(path + ": encoding failed (" + averr(e) + ")");
    }
};

bool VideoWriter::available() { return true; }

VideoWriter::VideoWriter(const std::string& path, int width, int height, int fps)
    : m_impl(std::make_unique<Impl>()) {
    av_log_set_level(AV_LOG_ERROR);  // the encoder's banner is not ours to print
    Impl& v = *m_impl;
    v.path = path;
    v.tmp = path + ".tmp";
    if (width % 2 || height % 2)
        throw Error(path + ": the video needs an even width and height (4:2:0), got " +
                    std::to_string(width) + "x" + std::to_string(height));
    const std::filesystem::path parent = std::filesystem::path(path).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent);
    if (avformat_alloc_output_context2(&v.fmt, nullptr, "mp4", v.tmp.c_str()) < 0 || !v.fmt)
        throw Error(path + ": FFmpeg has no MP4 muxer");
    const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
    m_codec = "libx264 (H.264)";
    if (!codec) {
        codec = avcodec_find_encoder(AV_CODEC_ID_MPEG4);
        m_codec = "mpeg4 (MPEG-4 part 2: this libavcodec has no H.264 encoder)";
    }
    if (!codec) throw Error(path + ": libavcodec has neither an H.264 nor an MPEG-4 encoder");
    v.stream = avformat_new_stream(v.fmt, nullptr);
    v.enc = avcodec_alloc_context3(codec);
    v.enc->width = width;
    v.enc->height = height;
    v.enc->time_base = AVRational{1, fps};
    v.enc->framerate = AVRational{fps, 1};
    v.enc->pix_fmt = AV_PIX_FMT_YUV420P;  // what every player decodes
    v.enc->gop_size = fps;
    if (v.fmt->oformat->flags & AVFMT_GLOBALHEADER) v.enc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    if (std::string(codec->name) == "libx264") {
        av_opt_set(v.enc->priv_data, "crf", "20", 0);
        av_opt_set(v.enc->priv_data, "preset", "medium", 0);
    } else {
        v.enc->bit_rate = int64_t(width) * height * fps / 4;
    }
    int e = avcodec_open2(v.enc, codec, nullptr);
    if (e < 0) throw Error(path + ": cannot open the encoder (" + averr(e) + ")");
    avcodec_parameters_from_context(v.stream->codecpar, v.enc);
    v.stream->time_base = v.enc->time_base;
    e = avio_open(&v.fmt->pb, v.tmp.c_str(), AVIO_FLAG_WRITE);
    if (e < 0) throw Error(path + ": cannot write (" + averr(e) + ")");
    // The index (moov) at the start of the file, moved there by the trailer: a player or a browser
    // starts before it has read the whole file.
    AVDictionary* options = nullptr;
    av_dict_set(&options, "movflags", "+faststart", 0);
    e = avformat_write_header(v.fmt, &options);
    av_dict_free(&options);
    if (e < 0) throw Error(path + ": cannot write the MP4 header (" + averr(e) + ")");
    v.frame = av_frame_alloc();
    v.frame->format = AV_PIX_FMT_YUV420P;
    v.frame->width = width;
    v.frame->height = height;
    if (av_frame_get_buffer(v.frame, 0) < 0) throw Error(path + ": out of memory");
    v.packet = av_packet_alloc();
    v.sws = sws_getContext(width, height, AV_PIX_FMT_RGBA, width, height, AV_PIX_FMT_YUV420P,
                           SWS_BICUBIC, nullptr, nullptr, nullptr);
    if (!v.sws) throw Error(path + ": no RGBA to YUV conversion");
}

VideoWriter::~VideoWriter() = default;

void VideoWriter::add(const Image& img) {
    Impl& v = *m_impl;
    if (img.width != v.enc->width || img.height != v.enc->height)
        throw Error(v.path + ": frame size changed");
    if (av_frame_make_writable(v.frame) < 0) throw Error(v.path + ": out of memory");
    const uint8_t* src[1] = {img.rgba.data()};
    const int stride[1] = {img.width * 4};
    sws_scale(v.sws, src, stride, 0, img.height, v.frame->data, v.frame->linesize);
    v.frame->pts = v.index++;
    v.drain(v.frame);
    ++m_frames;
}

void VideoWriter::finish() {
    Impl& v = *m_impl;
    if (v.finished) return;
    v.drain(nullptr);
    const int e = av_write_trailer(v.fmt);
    if (e < 0) throw Error(v.path + ": cannot finish the MP4 (" + averr(e) + ")");
    avio_closep(&v.fmt->pb);
    std::filesystem::rename(v.tmp, v.path);
    v.finished = true;
}

#else

struct VideoWriter::Impl {};
bool VideoWriter::available() { return false; }
VideoWriter::VideoWriter(const std::string& path, int, int, int) {
    throw Error(path + ": this orilla was built without FFmpeg's libraries (libavcodec-dev, "
                       "libavformat-dev, libswscale-dev): frames only");
}
VideoWriter::~VideoWriter() = default;
void VideoWriter::add(const Image&) {}
void VideoWriter::finish() {}

#endif

}  // namespace orilla::render

// H.264 in MP4 through libavcodec's send_frame/receive_packet API (FFmpeg 5, Debian 12).
#include "render/video_encoder.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libavutil/pixdesc.h>
#include <libswscale/swscale.h>
}

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace surge::render {

namespace {

std::string av_error(int code) {
    char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
    av_strerror(code, buf, sizeof buf);
    return buf;
}

}  // namespace

H264Level h264_level(int width, int height, double fps) {
    struct Row {
        int idc;
        long max_mbps, max_fs;
        int max_br, max_cpb;
    };
    // Rec. ITU-T H.264 Table A-1, from level 4.1 (MaxBR and MaxCPB for Baseline/Main).
    static constexpr Row kLevels[] = {
        {41, 245760, 8192, 50000, 62500},      {42, 522240, 8704, 50000, 62500},
        {50, 589824, 22080, 135000, 135000},   {51, 983040, 36864, 240000, 240000},
        {52, 2073600, 36864, 240000, 240000},  {60, 4177920, 139264, 240000, 240000},
        {61, 8355840, 139264, 480000, 480000}, {62, 16711680, 139264, 800000, 800000}};
    const long mbs = static_cast<long>((width + 15) / 16) * ((height + 15) / 16);
    for (const Row& r : kLevels) {
        if (mbs <= r.max_fs && mbs * fps <= static_cast<double>(r.max_mbps))
            return {r.idc, r.max_br, r.max_cpb};
    }
    return {};
}

struct VideoEncoder::Impl {
    std::string path;
    int width = 0;
    int height = 0;
    AVFormatContext* format = nullptr;
    AVCodecContext* codec = nullptr;
    AVStream* stream = nullptr;
    AVFrame* frame = nullptr;
    AVPacket* packet = nullptr;
    SwsContext* sws = nullptr;
    std::int64_t frames = 0;
    bool header_written = false;
    bool closed = false;

    [[noreturn]] void fail(const std::string& what, int code) const {
        throw std::runtime_error("video " + path + ": " + what +
                                 (code < 0 ? " (" + av_error(code) + ")" : std::string()));
    }

    // Sends one frame (nullptr: flush) and writes every packet the encoder has ready.
    void encode(AVFrame* f) {
        int rc = avcodec_send_frame(codec, f);
        if (rc < 0) fail("encoding failed", rc);
        for (;;) {
            rc = avcodec_receive_packet(codec, packet);
            if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return;
            if (rc < 0) fail("encoding failed", rc);
            // One frame interval each; without it the MP4's last sample has no duration and the
            // file reports a wrong average frame rate.
            if (packet->duration == 0) packet->duration = 1;
            av_packet_rescale_ts(packet, codec->time_base, stream->time_base);
            packet->stream_index = stream->index;
            rc = av_interleaved_write_frame(format, packet);  // takes the packet's data
            if (rc < 0) fail("writing failed", rc);
        }
    }

    void release() {
        sws_freeContext(sws);
        sws = nullptr;
        av_packet_free(&packet);
        av_frame_free(&frame);
        avcodec_free_context(&codec);
        if (format) {
            if (format->pb) avio_closep(&format->pb);
            avformat_free_context(format);
            format = nullptr;
        }
    }
};

VideoEncoder::VideoEncoder(const std::string& path, int width, int height,
                           const VideoOptions& options)
    : impl_(std::make_unique<Impl>()) {
    Impl& m = *impl_;
    m.path = path;
    m.width = width;  // the frames'
    m.height = height;
    try {
        if (options.downscale < 1) m.fail("downscale must be 1 or more", 0);
        if (options.downscale > 1) {  // the video's size
            width = (width / options.downscale) & ~1;
            height = (height / options.downscale) & ~1;
        }
        if (width <= 0 || height <= 0 || width % 2 || height % 2) {
            m.fail("size " + std::to_string(width) + "x" + std::to_string(height) +
                       " must be positive and even (yuv420p)",
                   0);
        }
        if (!(options.fps > 0.0)) m.fail("frame rate must be positive", 0);
        // libx264 prints its statistics at info level on every close; keep stderr for errors.
        // (libav's log level is process-wide; nothing else in surge logs through libav.)
        av_log_set_level(AV_LOG_ERROR);
        int rc = avformat_alloc_output_context2(&m.format, nullptr, "mp4", path.c_str());
        if (rc < 0 || !m.format) m.fail("cannot create an MP4 muxer", rc);
        const AVCodec* h264 = avcodec_find_encoder_by_name("libx264");
        if (!h264) m.fail("libavcodec has no libx264 encoder", 0);
        m.stream = avformat_new_stream(m.format, nullptr);
        m.codec = avcodec_alloc_context3(h264);
        if (!m.stream || !m.codec) m.fail("out of memory", 0);

        const AVRational rate = av_d2q(options.fps, 100000);
        m.codec->width = width;
        m.codec->height = height;
        m.codec->pix_fmt = AV_PIX_FMT_YUV420P;
        m.codec->framerate = rate;
        m.codec->time_base = av_inv_q(rate);
        m.codec->thread_count = std::max(0, options.threads);
        m.codec->gop_size = std::max(1, static_cast<int>(options.fps));  // a key frame a second
        // The level x264 would pick from the frame size alone (3.1 at 1280 x 720, 30 fps) caps
        // the rate at 14 Mbit/s, which constant quality exceeds on busy frames: a strict decoder
        // may refuse such a stream. So the level is chosen with room (h264_level), and its
        // rate and buffer limits are given to x264's rate control, which then keeps the stream
        // within them whatever the pictures.
        if (const H264Level lv = h264_level(width, height, options.fps); lv.level_idc > 0) {
            m.codec->level = lv.level_idc;
            m.codec->rc_max_rate = static_cast<std::int64_t>(lv.max_kbit_s) * 1000;
            m.codec->rc_buffer_size = lv.cpb_kbit * 1000;
        }
        // swscale's default RGB -> YUV matrix is BT.601, limited range: say so in the stream so
        // players convert back with the same matrix.
        m.codec->colorspace = AVCOL_SPC_SMPTE170M;
        m.codec->color_range = AVCOL_RANGE_MPEG;
        if (m.format->oformat->flags & AVFMT_GLOBALHEADER) {
            m.codec->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
        }
        AVDictionary* codec_opts = nullptr;
        av_dict_set(&codec_opts, "preset", options.preset.c_str(), 0);
        av_dict_set(&codec_opts, "crf", std::to_string(options.crf).c_str(), 0);
        rc = avcodec_open2(m.codec, h264, &codec_opts);
        av_dict_free(&codec_opts);
        if (rc < 0) m.fail("cannot open the H.264 encoder (libx264)", rc);
        rc = avcodec_parameters_from_context(m.stream->codecpar, m.codec);
        if (rc < 0) m.fail("cannot set stream parameters", rc);
        m.stream->time_base = m.codec->time_base;

        rc = avio_open(&m.format->pb, path.c_str(), AVIO_FLAG_WRITE);
        if (rc < 0) m.fail("cannot create the file", rc);
        AVDictionary* mux_opts = nullptr;
        // Index at the front so the video plays while it is still downloading / in a browser.
        av_dict_set(&mux_opts, "movflags", "+faststart", 0);
        rc = avformat_write_header(m.format, &mux_opts);
        av_dict_free(&mux_opts);
        if (rc < 0) m.fail("cannot write the MP4 header", rc);
        m.header_written = true;

        m.frame = av_frame_alloc();
        m.packet = av_packet_alloc();
        if (!m.frame || !m.packet) m.fail("out of memory", 0);
        m.frame->format = AV_PIX_FMT_YUV420P;
        m.frame->width = width;
        m.frame->height = height;
        rc = av_frame_get_buffer(m.frame, 0);
        if (rc < 0) m.fail("cannot allocate a frame", rc);
        m.sws = sws_getContext(m.width, m.height, AV_PIX_FMT_RGB24, width, height,
                               AV_PIX_FMT_YUV420P, options.downscale > 1 ? SWS_AREA : SWS_BILINEAR,
                               nullptr, nullptr, nullptr);
        if (!m.sws) m.fail("cannot create the RGB -> YUV converter", 0);
    } catch (...) {
        m.release();
        throw;
    }
}

VideoEncoder::~VideoEncoder() {
    try {
        close();
    } catch (...) {
        // Destructors must not throw; callers who care call close() themselves.
    }
    impl_->release();
}

void VideoEncoder::add_frame(const Image& image) {
    Impl& m = *impl_;
    if (m.closed) m.fail("frame after close()", 0);
    if (image.width != m.width || image.height != m.height) {
        m.fail("frame size " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                   " differs from the video's",
               0);
    }
    // The encoder may still hold a reference to the previous frame's buffers.
    int rc = av_frame_make_writable(m.frame);
    if (rc < 0) m.fail("cannot reuse the frame buffer", rc);
    // Bottom-up rows: start at the last row with a negative stride to flip while converting.
    const int stride = 3 * m.width;
    const std::uint8_t* src[1] = {image.rgb.data() +
                                  static_cast<std::size_t>(stride) * (m.height - 1)};
    const int src_stride[1] = {-stride};
    sws_scale(m.sws, src, src_stride, 0, m.height, m.frame->data, m.frame->linesize);
    m.frame->pts = m.frames++;
    m.encode(m.frame);
}

void VideoEncoder::close() {
    Impl& m = *impl_;
    if (m.closed || !m.header_written) return;
    m.closed = true;
    m.encode(nullptr);
    const int rc = av_write_trailer(m.format);
    if (rc < 0) m.fail("cannot finish the MP4 file", rc);
    avio_closep(&m.format->pb);
}

std::int64_t VideoEncoder::frames() const { return impl_->frames; }

VideoInfo probe_video(const std::string& path) {
    AVFormatContext* format = nullptr;
    int rc = avformat_open_input(&format, path.c_str(), nullptr, nullptr);
    if (rc < 0) throw std::runtime_error("cannot open video " + path + ": " + av_error(rc));
    struct Closer {
        AVFormatContext** f;
        ~Closer() { avformat_close_input(f); }
    } closer{&format};
    rc = avformat_find_stream_info(format, nullptr);
    if (rc < 0) throw std::runtime_error("cannot read video " + path + ": " + av_error(rc));
    const int index = av_find_best_stream(format, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
    if (index < 0) throw std::runtime_error("no video stream in " + path);
    const AVStream* stream = format->streams[index];
    VideoInfo info;
    info.codec = avcodec_get_name(stream->codecpar->codec_id);
    info.width = stream->codecpar->width;
    info.height = stream->codecpar->height;
    info.fps = av_q2d(stream->avg_frame_rate);
    info.level = stream->codecpar->level;
    if (const char* name =
            av_get_pix_fmt_name(static_cast<AVPixelFormat>(stream->codecpar->format)))
        info.pixel_format = name;
    // Count packets rather than trusting the header's nb_frames, so a truncated file shows.
    // Their sizes in decoding order give the bits of every window of one second of frames.
    std::vector<std::int64_t> bits;
    AVPacket* packet = av_packet_alloc();
    while (av_read_frame(format, packet) >= 0) {
        if (packet->stream_index == index) {
            ++info.frames;
            bits.push_back(8 * static_cast<std::int64_t>(packet->size));
        }
        av_packet_unref(packet);
    }
    av_packet_free(&packet);
    const auto per_second = static_cast<std::size_t>(std::max(1.0, std::round(info.fps)));
    std::int64_t window = 0;
    for (std::size_t i = 0; i < bits.size(); ++i) {
        window += bits[i];
        if (i >= per_second) window -= bits[i - per_second];
        info.peak_kbit_s = std::max(info.peak_kbit_s, window / 1000.0);
    }
    return info;
}

Image read_video_frame(const std::string& path, int index) {
    AVFormatContext* format = nullptr;
    int rc = avformat_open_input(&format, path.c_str(), nullptr, nullptr);
    if (rc < 0) throw std::runtime_error("cannot open video " + path + ": " + av_error(rc));
    AVCodecContext* codec = nullptr;
    AVPacket* packet = av_packet_alloc();
    AVFrame* frame = av_frame_alloc();
    SwsContext* sws = nullptr;
    struct Cleanup {
        AVFormatContext** f;
        AVCodecContext** c;
        AVPacket** p;
        AVFrame** fr;
        SwsContext** s;
        ~Cleanup() {
            sws_freeContext(*s);
            av_frame_free(fr);
            av_packet_free(p);
            avcodec_free_context(c);
            avformat_close_input(f);
        }
    } cleanup{&format, &codec, &packet, &frame, &sws};

    const AVCodec* decoder = nullptr;
    if (avformat_find_stream_info(format, nullptr) < 0) {
        throw std::runtime_error("cannot read video " + path);
    }
    const int stream = av_find_best_stream(format, AVMEDIA_TYPE_VIDEO, -1, -1, &decoder, 0);
    if (stream < 0 || !decoder) throw std::runtime_error("no decodable video stream in " + path);
    codec = avcodec_alloc_context3(decoder);
    if (!codec || avcodec_parameters_to_context(codec, format->streams[stream]->codecpar) < 0 ||
        avcodec_open2(codec, decoder, nullptr) < 0) {
        throw std::runtime_error("cannot open a decoder for " + path);
    }
    int decoded = 0;
    // Returns true once frame `index` is in `frame`.
    auto drain = [&]() {
        while (avcodec_receive_frame(codec, frame) == 0) {
            if (decoded++ == index) return true;
            av_frame_unref(frame);
        }
        return false;
    };
    bool found = false;
    while (!found && av_read_frame(format, packet) >= 0) {
        if (packet->stream_index == stream) avcodec_send_packet(codec, packet);
        av_packet_unref(packet);
        found = drain();
    }
    if (!found) {
        avcodec_send_packet(codec, nullptr);  // flush the frames the decoder still holds
        found = drain();
    }
    if (!found) {
        throw std::runtime_error(path + " has only " + std::to_string(decoded) + " frames");
    }
    Image image(frame->width, frame->height);
    sws = sws_getContext(frame->width, frame->height, static_cast<AVPixelFormat>(frame->format),
                         frame->width, frame->height, AV_PIX_FMT_RGB24, SWS_BILINEAR, nullptr,
                         nullptr, nullptr);
    if (!sws) throw std::runtime_error("cannot convert the decoded frame of " + path);
    // Write bottom-up: start at the last row with a negative stride.
    const int stride = 3 * image.width;
    std::uint8_t* dst[1] = {image.rgb.data() +
                            static_cast<std::size_t>(stride) * (image.height - 1)};
    const int dst_stride[1] = {-stride};
    sws_scale(sws, frame->data, frame->linesize, 0, frame->height, dst, dst_stride);
    return image;
}

}  // namespace surge::render

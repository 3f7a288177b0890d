#pragma once
// MP4 (H.264) written in-process with libavcodec/libavformat: Debian's VTK has no FFmpeg module
// and piping raw frames to an ffmpeg process would copy every frame once more. Frames arrive
// as rendered (RGB, bottom-up rows) and are converted to yuv420p with libswscale, flipping on
// the way.
#include <cstdint>
#include <memory>
#include <string>

#include "render/image.hpp"

namespace surge::render {

struct VideoOptions {
    double fps = 30.0;  // playback frame rate
    int crf = 20;       // x264 constant quality (lower = better, larger)
    // x264 speed/size trade-off. ultrafast encodes a 1280x720 frame in about half the time of
    // veryfast; the flat-coloured pictures stay small either way.
    std::string preset = "ultrafast";
    // Encoder threads; 0: libx264's choice (about 1.5 per core, plus lookahead). The render
    // sink encodes on its one thread, next to a running simulation.
    int threads = 1;
    // Scale the frames down by this factor as they are converted (swscale's area filter): the
    // video's size is the frames' divided by it, rounded down to even sides; 1: as given. The
    // report's previews use 2.
    int downscale = 1;
};

class VideoEncoder {
public:
    // Opens the file and the encoder for frames of width x height (before options.downscale);
    // throws std::runtime_error with libav's reason when the video's size is odd or zero,
    // libx264 is missing or the file can't be created.
    VideoEncoder(const std::string& path, int width, int height, const VideoOptions& options = {});
    // Finishes the file if close() was not called (errors then go unreported: call close()).
    ~VideoEncoder();
    VideoEncoder(const VideoEncoder&) = delete;
    VideoEncoder& operator=(const VideoEncoder&) = delete;

    // Encodes one frame of the size given at construction; throws std::runtime_error.
    void add_frame(const Image& image);
    // Flushes the encoder and writes the trailer (moov atom moved to the front, +faststart).
    void close();
    std::int64_t frames() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

struct VideoInfo {
    std::string codec;  // libavcodec's name, e.g. "h264"
    int width = 0;
    int height = 0;
    std::int64_t frames = 0;  // counted packets of the video stream
    double fps = 0.0;
    std::string pixel_format;  // libavutil's name, e.g. "yuv420p" (what players expect)
    int level = 0;             // the stream's H.264 level_idc, e.g. 41 for level 4.1
    double peak_kbit_s = 0.0;  // the largest bit count over any one second of frames
};

// The H.264 level (Rec. ITU-T H.264 Table A-1) a stream of this frame size and rate is
// written at: the smallest of 4.1 and above whose frame size and macroblock rate hold it, so
// that its bit-rate cap (50 Mbit/s at 4.1) lies far above what x264's constant quality needs
// for these pictures (measured 13-30 Mbit/s over one second at 1280 x 720, 30 fps). Level 4.1
// is what every hardware decoder of the last decade plays. level_idc 0: larger than level 6.2.
struct H264Level {
    int level_idc = 0;   // 10 x the level, e.g. 41
    int max_kbit_s = 0;  // MaxBR for Baseline/Main profiles [kbit/s]
    int cpb_kbit = 0;    // MaxCPB for Baseline/Main profiles [kbit]
};
H264Level h264_level(int width, int height, double fps);

// Reads a video file's first video stream; throws std::runtime_error when it can't.
VideoInfo probe_video(const std::string& path);

// Decodes the video up to frame `index` (0-based) and returns it as RGB, bottom-up rows like
// every Image, so tests can compare what was encoded with what a player shows. Throws
// std::runtime_error when the file can't be decoded or has fewer frames.
Image read_video_frame(const std::string& path, int index);

}  // namespace surge::render

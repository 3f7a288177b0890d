// MP4 output checked by decoding it with libavformat: codec, size, frame count, and the index
// (moov box) in front of the data, which is what +faststart promises.
#include "render/video_encoder.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <vector>

#include "image_compare.hpp"

using ::testing::HasSubstr;

namespace surge::render {
namespace {

Image gradient(int w, int h, int shift) {
    Image img(w, h);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            std::uint8_t* p = img.pixel(x, y);
            p[0] = static_cast<std::uint8_t>((x + shift) * 255 / w);
            p[1] = static_cast<std::uint8_t>(y * 255 / h);
            p[2] = 128;
        }
    }
    return img;
}

// Top-level MP4 box types in file order.
std::vector<std::string> top_level_boxes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::vector<std::string> types;
    for (;;) {
        unsigned char head[8];
        if (!in.read(reinterpret_cast<char*>(head), 8)) break;
        std::uint64_t size =
            (std::uint64_t(head[0]) << 24) | (head[1] << 16) | (head[2] << 8) | head[3];
        types.emplace_back(reinterpret_cast<char*>(head + 4), 4);
        std::uint64_t header = 8;
        if (size == 1) {  // 64-bit size follows
            unsigned char big[8];
            if (!in.read(reinterpret_cast<char*>(big), 8)) break;
            size = 0;
            for (unsigned char b : big) size = (size << 8) | b;
            header = 16;
        }
        if (size < header) break;
        in.seekg(static_cast<std::streamoff>(size - header), std::ios::cur);
    }
    return types;
}

TEST(VideoEncoder, WritesH264Mp4WithEveryFrame) {
    const auto path = (test::output_dir() / "encoder_test.mp4").string();
    {
        VideoEncoder video(path, 320, 180, VideoOptions{25.0, 20, "veryfast"});
        for (int i = 0; i < 12; ++i) video.add_frame(gradient(320, 180, 7 * i));
        video.close();
        EXPECT_EQ(video.frames(), 12);
    }
    const VideoInfo info = probe_video(path);
    EXPECT_EQ(info.codec, "h264");
    EXPECT_EQ(info.width, 320);
    EXPECT_EQ(info.height, 180);
    EXPECT_EQ(info.frames, 12);
    EXPECT_NEAR(info.fps, 25.0, 1e-6);

    const auto boxes = top_level_boxes(path);
    const auto moov = std::find(boxes.begin(), boxes.end(), "moov");
    const auto mdat = std::find(boxes.begin(), boxes.end(), "mdat");
    ASSERT_NE(moov, boxes.end());
    ASSERT_NE(mdat, boxes.end());
    EXPECT_LT(moov - boxes.begin(), mdat - boxes.begin()) << "moov must precede mdat";
}

TEST(VideoEncoder, DecodedFramesShowWhatWasEncodedTheRightWayUp) {
    // Red grows to the right and green upwards (rows are bottom-up): a flipped or colour-swapped
    // video shows at once, while H.264 at crf 20 keeps a smooth gradient within a few levels.
    const auto path = (test::output_dir() / "decode_test.mp4").string();
    std::vector<Image> frames;
    {
        VideoEncoder video(path, 320, 180);
        for (int i = 0; i < 5; ++i) {
            frames.push_back(gradient(320, 180, 20 * i));
            video.add_frame(frames.back());
        }
        video.close();
    }
    for (int i : {0, 4}) {
        const Image decoded = read_video_frame(path, i);
        ASSERT_EQ(decoded.width, 320);
        ASSERT_EQ(decoded.height, 180);
        double err = 0.0;
        for (std::size_t k = 0; k < decoded.rgb.size(); ++k) {
            err += std::abs(int(decoded.rgb[k]) - int(frames[i].rgb[k]));
        }
        EXPECT_LT(err / decoded.rgb.size(), 4.0) << "mean absolute difference, frame " << i;
    }
    EXPECT_THROW(read_video_frame(path, 5), std::runtime_error);
}

// downscale 2 (the report's previews): the video is half the frames' size, rounded down to even
// sides, and shows the same picture: each decoded pixel against the mean of its 2 x 2 block.
TEST(VideoEncoder, DownscaledFramesShowTheSamePictureAtHalfSize) {
    const auto path = (test::output_dir() / "downscale_test.mp4").string();
    const Image frame = gradient(320, 182, 0);  // 160 x 91 -> 160 x 90
    {
        VideoEncoder video(path, 320, 182, VideoOptions{30.0, 20, "ultrafast", 1, 2});
        for (int i = 0; i < 3; ++i) video.add_frame(frame);
        video.close();
    }
    const Image decoded = read_video_frame(path, 2);
    ASSERT_EQ(decoded.width, 160);
    ASSERT_EQ(decoded.height, 90);
    double err = 0.0;
    for (int y = 1; y < 89; ++y)
        for (int x = 1; x < 159; ++x)
            for (int c = 0; c < 3; ++c) {
                const int block =
                    (frame.pixel(2 * x, 2 * y)[c] + frame.pixel(2 * x + 1, 2 * y)[c] +
                     frame.pixel(2 * x, 2 * y + 1)[c] + frame.pixel(2 * x + 1, 2 * y + 1)[c]) /
                    4;
                err += std::abs(int(decoded.pixel(x, y)[c]) - block);
            }
    EXPECT_LT(err / (158.0 * 88 * 3), 5.0) << "mean absolute difference";
}

TEST(H264Level, TheSmallestLevelFromFourOneThatHoldsTheFrames) {
    EXPECT_EQ(h264_level(1280, 720, 30).level_idc, 41);  // the renderer's default frame
    EXPECT_EQ(h264_level(1280, 720, 30).max_kbit_s, 50000);
    EXPECT_EQ(h264_level(1920, 1080, 60).level_idc, 42);  // 8160 MBs at 60 fps
    EXPECT_EQ(h264_level(3840, 2160, 30).level_idc, 51);
    EXPECT_EQ(h264_level(8192, 4320, 30).level_idc, 60);
    EXPECT_EQ(h264_level(8192, 4320, 120).level_idc, 62);
    EXPECT_EQ(h264_level(8208, 4352, 30).level_idc, 0);  // 139,536 MBs: beyond level 6.2
}

// Noise is the hardest picture there is: at constant quality 4 a 1280 x 720 frame
// takes several Mbit, hundreds of Mbit/s at 30 fps. The stream must still keep level 4.1's limits:
// no second of frames above its rate cap plus its buffer (Annex C's bound), and the level tagged.
TEST(VideoEncoder, KeepsTheTaggedLevelsBitRateOnNoise) {
    const auto path = (test::output_dir() / "encoder_noise.mp4").string();
    const int w = 1280, h = 720;
    std::uint32_t seed = 12345;
    {
        VideoEncoder video(path, w, h, VideoOptions{30.0, 4, "ultrafast"});
        for (int i = 0; i < 45; ++i) {
            Image img(w, h);
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x)
                    for (int c = 0; c < 3; ++c) {
                        seed = seed * 1664525u + 1013904223u;
                        img.pixel(x, y)[c] = static_cast<std::uint8_t>(seed >> 24);
                    }
            video.add_frame(img);
        }
        video.close();
    }
    const VideoInfo info = probe_video(path);
    const H264Level lv = h264_level(w, h, 30);
    EXPECT_EQ(info.frames, 45);
    EXPECT_EQ(info.level, lv.level_idc);
    EXPECT_GT(info.peak_kbit_s, 0.25 * lv.max_kbit_s) << "the noise should fill the cap";
    EXPECT_LE(info.peak_kbit_s, lv.max_kbit_s + lv.cpb_kbit) << "over level 4.1's bound";
}

TEST(VideoEncoder, RejectsOddSizesWithAClearMessage) {
    const auto path = (test::output_dir() / "odd.mp4").string();
    try {
        VideoEncoder video(path, 321, 180);
        FAIL() << "expected std::runtime_error";
    } catch (const std::runtime_error& e) {
        EXPECT_THAT(std::string(e.what()), HasSubstr("even")) << e.what();
    }
}

TEST(VideoEncoder, RejectsAFrameOfTheWrongSize) {
    const auto path = (test::output_dir() / "wrong_size.mp4").string();
    VideoEncoder video(path, 320, 180);
    EXPECT_THROW(video.add_frame(gradient(160, 90, 0)), std::runtime_error);
}

TEST(VideoEncoder, ReportsAnUnwritablePath) {
    EXPECT_THROW(VideoEncoder("/nonexistent-dir/x/video.mp4", 320, 180), std::runtime_error);
}

TEST(ProbeVideo, ThrowsForAMissingFile) {
    EXPECT_THROW(probe_video("/nonexistent-dir/none.mp4"), std::runtime_error);
}

}  // namespace
}  // namespace surge::render

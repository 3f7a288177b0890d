// ParaView files: what is written is read back exactly (positions, kinds, bodies, velocities,
// pressures, frame fields and scene), and the sink writes one file per frame plus the .pvd.
#include "render/vtp_writer.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "image_compare.hpp"
#include "test_scenes.hpp"

using ::testing::HasSubstr;

namespace surge::render {
namespace {

TEST(Vtp, RoundTripGivesTheSameFrameAndScene) {
    const auto s = test::small_scene();
    const auto path = (test::output_dir() / "roundtrip.vtp").string();
    write_vtp_frame(path, s.frame, s.info);
    const sim::Frame f = read_vtp_frame(path);
    ASSERT_EQ(f.x.size(), s.frame.x.size());
    for (std::size_t i = 0; i < f.x.size(); ++i) {
        EXPECT_EQ(f.x[i], s.frame.x[i]) << i;  // doubles written in binary: exact
        EXPECT_EQ(f.v[i], s.frame.v[i]) << i;
        EXPECT_EQ(f.p[i], s.frame.p[i]) << i;
        EXPECT_EQ(f.kind[i], s.frame.kind[i]) << i;
        EXPECT_EQ(f.body[i], s.frame.body[i]) << i;
    }
    EXPECT_EQ(f.time, s.frame.time);
    EXPECT_EQ(f.step, s.frame.step);
    EXPECT_EQ(f.index, s.frame.index);
    EXPECT_EQ(f.load, s.frame.load);
    EXPECT_EQ(f.load_avg, s.frame.load_avg);
    EXPECT_EQ(f.impact_time, s.frame.impact_time);

    const sim::SceneInfo info = read_vtp_scene(path);
    EXPECT_EQ(info.case_name, s.info.case_name);
    EXPECT_EQ(info.l0, s.info.l0);
    EXPECT_EQ(info.slope_rad, s.info.slope_rad);
    EXPECT_EQ(info.meter_x, s.info.meter_x);
    EXPECT_EQ(info.domain_min, s.info.domain_min);
    EXPECT_EQ(info.domain_max, s.info.domain_max);
    EXPECT_EQ(info.body_count, s.info.body_count);
}

TEST(Vtp, ReadingSomethingElseSaysWhat) {
    const auto path = (test::output_dir() / "not_a_vtp.vtp").string();
    std::ofstream(path) << "hello";
    EXPECT_THROW(read_vtp_frame(path), std::runtime_error);
    EXPECT_THROW(read_vtp_frame("/nonexistent-dir/x.vtp"), std::runtime_error);
}

// A file whose values no run writes (a damaged or hand-made file) is refused, naming the file
// and the point, instead of reaching the renderer: a non-finite value once indexed past the
// colour table, an unknown kind past the draw order.
TEST(Vtp, NonFiniteValuesAndUnknownKindsAreRefused) {
    const auto s = test::small_scene();
    auto refused = [&](const char* name, auto&& damage, const char* words) {
        sim::Frame f = s.frame;
        damage(f);
        const auto path = (test::output_dir() / name).string();
        write_vtp_frame(path, f, s.info);
        try {
            read_vtp_frame(path);
            ADD_FAILURE() << name << ": read without an error";
        } catch (const std::runtime_error& e) {
            const std::string what = e.what();
            EXPECT_THAT(what, HasSubstr(path + ": point 1: "));
            EXPECT_THAT(what, HasSubstr(words));
        }
    };
    const double nan = std::numeric_limits<double>::quiet_NaN();
    refused(
        "nan_v.vtp", [&](sim::Frame& f) { f.v[1].x() = nan; }, "not a finite number");
    refused(
        "inf_p.vtp", [&](sim::Frame& f) { f.p[1] = std::numeric_limits<float>::infinity(); },
        "not a finite number");
    refused(
        "nan_x.vtp", [&](sim::Frame& f) { f.x[1].y() = nan; }, "not a finite number");
    refused(
        "kind.vtp", [&](sim::Frame& f) { f.kind[1] = static_cast<sim::Kind>(7); },
        "kind 7 (expected 0 fluid, 1 wall, 2 dummy or 3 rigid)");
}

TEST(VtpSink, WritesAFilePerFrameAndTheCollection) {
    const auto dir = test::output_dir() / "vtp_sink";
    std::filesystem::remove_all(dir);
    const auto s = test::small_scene();
    VtpSink sink(dir.string());
    sink.begin(s.info);
    for (int i = 0; i < 3; ++i) {
        auto f = std::make_shared<sim::Frame>(s.frame);
        f->index = i;
        f->time = 0.5 + 0.01 * i;
        sink.consume(f);
    }
    ASSERT_TRUE(sink.finish(sim::RunRecord{})) << sink.error();
    for (int i = 0; i < 3; ++i) {
        char name[64];
        std::snprintf(name, sizeof name, "particles/particles_%05d.vtp", i);
        ASSERT_TRUE(std::filesystem::exists(dir / name)) << name;
        EXPECT_NEAR(read_vtp_frame((dir / name).string()).time, 0.5 + 0.01 * i, 1e-15);
    }
    std::ifstream pvd(dir / "particles.pvd");
    std::stringstream text;
    text << pvd.rdbuf();
    EXPECT_THAT(text.str(), HasSubstr("type=\"Collection\""));
    EXPECT_THAT(text.str(), HasSubstr("timestep=\"0.52\""));
    EXPECT_THAT(text.str(), HasSubstr("file=\"particles/particles_00002.vtp\""));

    // Read back with VTK's XML parser: every frame, in order, with its time as written.
    const auto sets = read_pvd_collection((dir / "particles.pvd").string());
    ASSERT_EQ(sets.size(), 3u);
    EXPECT_EQ(sets[2].timestep, "0.52");
    EXPECT_EQ(sets[2].file, "particles/particles_00002.vtp");
    // Cut short (a run killed while writing it, by hand), not XML, or a DataSet without a
    // file: refused, naming the file.
    const std::string whole = text.str();
    auto refused = [&](const std::string& content, const char* what) {
        const auto bad = (dir / "bad.pvd").string();
        std::ofstream(bad) << content;
        try {
            read_pvd_collection(bad);
            ADD_FAILURE() << "accepted: " << content;
        } catch (const std::runtime_error& e) {
            EXPECT_THAT(std::string(e.what()), HasSubstr(bad)) << e.what();
            EXPECT_THAT(std::string(e.what()), HasSubstr(what)) << e.what();
        }
    };
    refused(whole.substr(0, whole.size() - 20), "truncated");
    refused("hello", "not a ParaView collection");
    refused("<VTKFile type=\"Collection\"><Collection><DataSet timestep=\"0\"/></Collection>"
            "</VTKFile>",
            "without a file attribute");
}

}  // namespace
}  // namespace surge::render

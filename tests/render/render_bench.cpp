// surge_render_bench: milliseconds per 1280x720 frame for render, read-back, H.264 encode and
// PNG, at about 1k, 10k and 100k particles. Not a test: a number to watch when the renderer
// changes (goal: render + read-back + encode <= 15 ms for 10,000 particles).
//
// Two scenes: "dense", every particle inside the highspeed window (small discs filling most
// of the picture: the worst case), and "flume", the paper's 7 mm particles on a flume as long
// as the count needs, seen by the highspeed and overview cameras (what a run looks like).
// Wall times depend on what else the machine runs; the CPU column (all threads, llvmpipe's
// included) does much less.
//
//   surge_render_bench [frames=40] [out_dir=/tmp]
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "render/offscreen_context.hpp"
#include "render/particle_renderer.hpp"
#include "render/png_writer.hpp"
#include "render/video_encoder.hpp"
#include "test_scenes.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double process_cpu_ms() {
    timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

struct Stat {
    std::vector<double> ms;
    double median() const {
        if (ms.empty()) return 0.0;
        std::vector<double> v = ms;
        std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
        return v[v.size() / 2];
    }
};

void run(const char* scene_name, surge::render::test::TestScene scene, const std::string& camera,
         int frames, const std::filesystem::path& out) {
    using namespace surge::render;
    RenderOptions o;
    o.camera = camera;
    if (std::string e = validate(o, scene.info); !e.empty()) {
        std::fprintf(stderr, "%s\n", e.c_str());
        std::exit(1);
    }
    OffscreenContext context(o.width, o.height);
    ParticleRenderer renderer(context, o, scene.info);
    VideoEncoder video((out / "surge_render_bench.mp4").string(), o.width, o.height);
    Image image;
    Stat render, read, encode, sum, png;
    double cpu = 0.0;
    for (int i = 0; i < frames + 3; ++i) {
        // Move the water a little so every frame is new work for the encoder too.
        for (std::size_t k = 0; k < scene.frame.x.size(); ++k) {
            if (scene.frame.kind[k] == surge::sim::Kind::Fluid) scene.frame.x[k].x() += 1e-4;
        }
        scene.frame.time += 0.001;
        const double cpu0 = process_cpu_ms();
        auto t0 = Clock::now();
        renderer.draw(scene.frame);
        const double t_render = ms_since(t0);
        t0 = Clock::now();
        context.read_rgb(image);
        const double t_read = ms_since(t0);
        t0 = Clock::now();
        video.add_frame(image);
        const double t_encode = ms_since(t0);
        const double cpu1 = process_cpu_ms();
        t0 = Clock::now();
        if (i % 4 == 0) write_png((out / "surge_render_bench.png").string(), image);
        const double t_png = ms_since(t0);
        if (i < 3) continue;  // shader compilation, first buffer allocations
        cpu += cpu1 - cpu0;
        render.ms.push_back(t_render);
        read.ms.push_back(t_read);
        encode.ms.push_back(t_encode);
        sum.ms.push_back(t_render + t_read + t_encode);
        if (i % 4 == 0) png.ms.push_back(t_png);
    }
    video.close();
    std::printf("%-6s %-9s %9zu %8.2f %9.2f %8.2f %8.2f %8.2f %8.2f\n", scene_name, camera.c_str(),
                scene.frame.x.size(), render.median(), read.median(), encode.median(), sum.median(),
                cpu / frames, png.median());
}

}  // namespace

int main(int argc, char** argv) {
    const int frames = argc > 1 ? std::max(1, std::atoi(argv[1])) : 40;
    const std::filesystem::path out = argc > 2 ? argv[2] : "/tmp";
    std::printf("1280x720, %d frames after 3 warm-up frames; median ms per frame\n", frames);
    std::printf("%-6s %-9s %9s %8s %9s %8s %8s %8s %8s\n", "scene", "camera", "particles", "render",
                "read-back", "encode", "sum", "sum cpu", "png");
    for (int n : {1000, 10000, 100000}) {
        run("dense", surge::render::test::bench_scene(n), "highspeed", frames, out);
    }
    for (int n : {1000, 10000, 100000}) {
        run("flume", surge::render::test::paper_flume_scene(n), "highspeed", frames, out);
        run("flume", surge::render::test::paper_flume_scene(n), "overview", frames, out);
    }
    return 0;
}

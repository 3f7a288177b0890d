// RenderSink: the step loop hands frames over a bounded queue; one render thread creates the GL
// context, renders, reads back, writes PNG, encodes and collects contact-sheet candidates, and
// at finish writes the run-level pictures. Every GL call of a run happens on that one thread.
#include "render/render_sink.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <mutex>
#include <thread>

#include "render/offscreen_context.hpp"
#include "render/png_writer.hpp"

namespace surge::render {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace

struct RenderSink::Impl {
    RenderSinkOptions options;
    sim::SceneInfo scene;
    std::thread thread;

    mutable std::mutex mutex;  // guards everything below
    std::condition_variable not_empty;
    std::condition_variable not_full;
    std::deque<std::shared_ptr<const sim::Frame>> queue;
    bool closing = false;  // finish(): render what is queued, then write the run's pictures
    bool abort = false;    // destroyed without finish(): stop at once
    bool finished = false;
    std::vector<std::string> written;  // outputs() (guarded by mutex)
    // Frames handed over and not yet done with (queued or in hand); read by busy() each step
    // without the mutex.
    std::atomic<int> in_hand{0};
    sim::RunRecord record;
    std::string error;

    struct Stage {
        double total_ms = 0.0;
        std::size_t count = 0;
        void add(double ms) {
            total_ms += ms;
            ++count;
        }
        double mean() const { return count ? total_ms / count : 0.0; }
    };
    Stage render, readback, png, encode, sheet, wait;
    std::size_t rendered = 0;

    // Messages name the files relative to the output folder: `surge run` writes into a staging
    // folder and moves the outputs on, so its path would name a place that is gone.
    void fail(std::string what) {
        const std::string prefix = (std::filesystem::path(options.out_dir) / "").string();
        for (auto at = what.find(prefix); at != std::string::npos; at = what.find(prefix, at))
            what.erase(at, prefix.size());
        std::lock_guard lock(mutex);
        if (error.empty()) {
            error = what;
        } else if (error.find(what) == std::string::npos) {
            error += "; " + what;
        }
    }

    std::string frame_path(int index) const {
        char name[32];
        std::snprintf(name, sizeof name, "frame_%05d.png", index);
        return (std::filesystem::path(options.out_dir) / "frames" / name).string();
    }

    void wrote(std::string what) {
        std::lock_guard lock(mutex);
        written.push_back(std::move(what));
    }

    void run();
};

// Each output fails on its own: a video that cannot be written (a full disk) is removed and
// reported, while the frames, the contact sheet and the load plot go on; only a renderer that
// cannot draw stops every picture.
void RenderSink::Impl::run() {
    const RenderOptions& ro = options.render;
    const std::filesystem::path dir(options.out_dir);
    const std::filesystem::path video_path = dir / (options.case_name + ".mp4");
    std::unique_ptr<OffscreenContext> context;
    std::unique_ptr<ParticleRenderer> renderer;
    std::unique_ptr<VideoEncoder> video;
    std::unique_ptr<ContactSheet> contact, peak_sheet;
    Image image;
    bool drawing = true, frames_ok = options.frames_png;
    try {
        context = std::make_unique<OffscreenContext>(ro.width, ro.height);
        renderer = std::make_unique<ParticleRenderer>(*context, ro, scene);
    } catch (const std::exception& e) {
        fail(std::string("renderer: ") + e.what());
        drawing = false;
    }
    auto drop_video = [&](const std::string& why) {
        fail(why + "; the unfinished video was removed");
        try {
            video.reset();
        } catch (const std::exception&) {
        }
        std::error_code ec;
        std::filesystem::remove(video_path, ec);
    };
    if (drawing && options.video) {
        try {
            video = std::make_unique<VideoEncoder>(video_path.string(), ro.width, ro.height,
                                                   options.video_options);
        } catch (const std::exception& e) {
            drop_video(e.what());
        }
    }
    if (drawing && options.contact_sheet) {
        try {
            contact = std::make_unique<ContactSheet>(options.sheet, ro.width, ro.height);
        } catch (const std::exception& e) {
            fail(std::string("contact sheet: ") + e.what());
        }
    }
    if (drawing && options.contact_sheet && options.peak_sheet_enabled) {
        try {
            peak_sheet = std::make_unique<ContactSheet>(options.peak_sheet, ro.width, ro.height);
        } catch (const std::exception& e) {
            fail(std::string("peak sheet: ") + e.what());
        }
    }

    for (;;) {
        std::shared_ptr<const sim::Frame> frame;
        {
            std::unique_lock lock(mutex);
            not_empty.wait(lock, [&] { return !queue.empty() || closing || abort; });
            if (abort || queue.empty()) break;  // queue empty here means closing
            frame = std::move(queue.front());
            queue.pop_front();
        }
        not_full.notify_one();
        struct Done {  // the frame is done with on every way out of this iteration
            std::atomic<int>& n;
            ~Done() { --n; }
        } done{in_hand};
        // After a failure frames are still taken off the queue, so the step loop never blocks.
        if (!drawing || (!frames_ok && !video && !contact && !peak_sheet)) continue;
        double t_render = -1.0, t_read = -1.0, t_png = -1.0, t_encode = -1.0, t_sheet = -1.0;
        try {
            auto t0 = Clock::now();
            renderer->draw(*frame);
            t_render = ms_since(t0);
            t0 = Clock::now();
            context->read_rgb(image);
            t_read = ms_since(t0);
        } catch (const std::exception& e) {
            fail(std::string("frame ") + std::to_string(frame->index) + ": " + e.what());
            drawing = false;
            continue;
        }
        if (frames_ok) {
            try {
                const auto t0 = Clock::now();
                write_png(frame_path(frame->index), image);
                t_png = ms_since(t0);
            } catch (const std::exception& e) {
                fail(std::string("frame ") + std::to_string(frame->index) + ": " + e.what());
                frames_ok = false;
            }
        }
        if (video) {
            try {
                const auto t0 = Clock::now();
                video->add_frame(image);
                t_encode = ms_since(t0);
            } catch (const std::exception& e) {
                drop_video(e.what());
            }
        }
        if (contact) {
            try {
                const auto t0 = Clock::now();
                contact->offer(frame->time, frame->impact_time, image);
                t_sheet = ms_since(t0);
            } catch (const std::exception& e) {
                fail(std::string("contact sheet: ") + e.what());
                contact.reset();
            }
        }
        if (peak_sheet) {
            try {
                const auto t0 = Clock::now();
                peak_sheet->offer(frame->time, frame->peak_time, image);
                t_sheet = std::max(t_sheet, 0.0) + ms_since(t0);
            } catch (const std::exception& e) {
                fail(std::string("peak sheet: ") + e.what());
                peak_sheet.reset();
            }
        }
        std::lock_guard lock(mutex);
        render.add(t_render);
        readback.add(t_read);
        if (t_png >= 0.0) png.add(t_png);
        if (t_encode >= 0.0) encode.add(t_encode);
        if (t_sheet >= 0.0) sheet.add(t_sheet);
        ++rendered;
    }

    bool do_finish;
    sim::RunRecord rec;
    {
        std::lock_guard lock(mutex);
        do_finish = closing && !abort;
        rec = record;
    }
    if (do_finish) {
        if (frames_ok && drawing && rendered > 0) wrote("frames/");
        if (video) {
            try {
                video->close();
                wrote(video_path.filename().string());
            } catch (const std::exception& e) {
                drop_video(e.what());
            }
        }
        auto write_sheet = [&](const ContactSheet& strip, double anchor, const char* file,
                               const char* what) {
            try {
                write_png((dir / file).string(), strip.compose(anchor), PngSpeed::Small);
                wrote(file);
            } catch (const std::exception& e) {
                fail(std::string(what) + ": " + e.what());
            }
        };
        if (contact) write_sheet(*contact, rec.impact_time, "contact_sheet.png", "contact sheet");
        // Only a run with an impact has a peak to show.
        if (peak_sheet && rec.peak_time >= 0.0)
            write_sheet(*peak_sheet, rec.peak_time, "peak_sheet.png", "peak sheet");
    }
    if (do_finish && options.load_plot) {
        try {
            LoadPlotOptions plot = options.plot;
            if (plot.title.empty()) plot.title = options.case_name;
            write_load_plot((dir / "load.png").string(), rec, plot);
            wrote("load.png");
        } catch (const std::exception& e) {
            fail(std::string("load plot: ") + e.what());
        }
    }
    // GL objects go before their context, on this thread.
    try {
        video.reset();
        renderer.reset();
        context.reset();
    } catch (const std::exception& e) {
        fail(std::string("renderer shutdown: ") + e.what());
    }
}

RenderSink::RenderSink(RenderSinkOptions options) : impl_(std::make_unique<Impl>()) {
    impl_->options = std::move(options);
    if (impl_->options.queue_capacity == 0) impl_->options.queue_capacity = 1;
}

RenderSink::~RenderSink() {
    if (impl_->thread.joinable()) {
        {
            std::lock_guard lock(impl_->mutex);
            impl_->abort = true;
        }
        impl_->not_empty.notify_all();
        impl_->not_full.notify_all();
        impl_->thread.join();
    }
}

void RenderSink::begin(const sim::SceneInfo& info) {
    Impl& m = *impl_;
    m.scene = info;
    if (std::string e = validate(m.options.render, info, nullptr, m.options.video); !e.empty()) {
        m.fail(e);
        return;
    }
    std::error_code ec;
    std::filesystem::create_directories(m.options.out_dir, ec);
    if (m.options.frames_png) {
        std::filesystem::create_directories(std::filesystem::path(m.options.out_dir) / "frames",
                                            ec);
    }
    if (ec) {
        m.fail("cannot create output directory " + m.options.out_dir + ": " + ec.message());
        return;
    }
    prefer_raster_threads(m.options.raster_threads);
    m.thread = std::thread([&m] { m.run(); });
}

void RenderSink::consume(std::shared_ptr<const sim::Frame> frame) {
    Impl& m = *impl_;
    if (!m.thread.joinable() || !frame) return;  // not begun, or invalid options (reported)
    const auto t0 = Clock::now();
    {
        std::unique_lock lock(m.mutex);
        m.not_full.wait(lock, [&] { return m.queue.size() < m.options.queue_capacity || m.abort; });
        if (m.abort) return;
        m.queue.push_back(std::move(frame));
        ++m.in_hand;
        m.wait.add(ms_since(t0));
    }
    m.not_empty.notify_one();
}

bool RenderSink::busy() const { return impl_->in_hand.load(std::memory_order_relaxed) > 0; }

bool RenderSink::finish(const sim::RunRecord& record) {
    Impl& m = *impl_;
    {
        std::lock_guard lock(m.mutex);
        if (m.finished) return m.error.empty();
        m.finished = true;
        m.record = record;
        m.closing = true;
    }
    if (m.thread.joinable()) {
        m.not_empty.notify_all();
        m.thread.join();
    } else {
        std::lock_guard lock(m.mutex);
        if (m.error.empty()) m.error = "render sink was never begun";
    }
    std::lock_guard lock(m.mutex);
    return m.error.empty();
}

std::string RenderSink::error() const {
    std::lock_guard lock(impl_->mutex);
    return impl_->error;
}

std::vector<std::string> RenderSink::outputs() const {
    std::lock_guard lock(impl_->mutex);
    return impl_->written;
}

std::vector<std::pair<std::string, double>> RenderSink::timings() const {
    const Impl& m = *impl_;
    std::lock_guard lock(m.mutex);
    return {{"render", m.render.mean()},
            {"readback", m.readback.mean()},
            {"png", m.png.mean()},
            {"encode", m.encode.mean()},
            {"contact_sheet", m.sheet.mean()},
            {"queue_wait", m.wait.mean()}};
}

std::size_t RenderSink::frames_rendered() const {
    std::lock_guard lock(impl_->mutex);
    return impl_->rendered;
}

}  // namespace surge::render

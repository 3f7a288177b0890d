// Contact sheet: thumbnail selection while frames stream past, then a CPU composition with
// FreeType labels (text_image.hpp), so composing needs no GL context.
#include "render/contact_sheet.hpp"

extern "C" {
#include <libswscale/swscale.h>
}

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>
#include <stdexcept>

#include "render/text_image.hpp"

namespace surge::render {

namespace {

struct Thumb {
    double time = 0.0;
    Image image;
};
using ThumbPtr = std::shared_ptr<const Thumb>;

// "impact -200 ms", "impact +1.50 s", "peak +2 ms"; "2.580 s" without an anchor.
std::string time_label(double time, double anchor_time, bool peak) {
    char buf[48];
    if (anchor_time >= 0.0) {
        // Whole milliseconds, and no "-0" when the anchor differs by rounding alone; a second
        // or more in seconds.
        const double ms = std::round((time - anchor_time) * 1e3) + 0.0;
        const char* anchor = peak ? "peak" : "impact";
        if (std::abs(ms) >= 1000.0)
            std::snprintf(buf, sizeof buf, "%s %+.2f s", anchor, ms * 1e-3);
        else
            std::snprintf(buf, sizeof buf, "%s %+.0f ms", anchor, ms);
    } else {
        std::snprintf(buf, sizeof buf, "%.3f s", time);
    }
    return buf;
}

}  // namespace

struct ContactSheet::Impl {
    ContactSheetOptions options;
    int frame_width = 0;
    int frame_height = 0;
    int thumb_width = 0;
    int thumb_height = 0;
    SwsContext* sws = nullptr;

    double last_time = 0.0;
    double dt = 0.0;  // last frame interval
    std::int64_t count = 0;

    // Frames that may turn out to be before-impact targets, while the impact is unknown.
    double history_span = 0.0;
    std::deque<ThumbPtr> history;
    // Once the impact is known: the nearest frame to each target (nullptr: none close enough).
    double picked_impact = -1.0;
    std::vector<ThumbPtr> picks;
    // Every stride-th frame, thinned by halves: an even spread over the run of any length.
    std::vector<ThumbPtr> spread;
    std::int64_t stride = 1;

    // Between cap/2 and cap frames spread over the run, so the fallback's pictures are within
    // run/cap of evenly spaced.
    std::size_t spread_cap() const { return std::max<std::size_t>(8 * options.times.size(), 32); }

    ThumbPtr make_thumb(double time, const Image& frame) const {
        auto t = std::make_shared<Thumb>();
        t->time = time;
        t->image = Image(thumb_width, thumb_height);
        const std::uint8_t* src[1] = {frame.rgb.data()};
        const int src_stride[1] = {3 * frame.width};
        std::uint8_t* dst[1] = {t->image.rgb.data()};
        const int dst_stride[1] = {3 * thumb_width};
        sws_scale(sws, src, src_stride, 0, frame_height, dst, dst_stride);
        return t;
    }

    void consider(const ThumbPtr& t) {
        for (std::size_t k = 0; k < options.times.size(); ++k) {
            const double target = picked_impact + options.times[k];
            const double d = std::abs(t->time - target);
            // Only a frame within one interval can be "the frame at that time".
            if (d > dt * 0.5 + 1e-9 && d > 1e-12) continue;
            if (!picks[k] || d < std::abs(picks[k]->time - target)) picks[k] = t;
        }
    }

    bool peak_mode() const { return options.anchor == ContactSheetOptions::Anchor::Peak; }
    // Around a peak the picks of the largest load the run judged are used, whatever the final
    // figure (which can lie in the run's last window / 2 samples, which the frames there do not
    // see: they carry the loop's judged peak).
    bool picks_around_peak() const {
        return peak_mode() && picked_impact >= 0.0 &&
               std::any_of(picks.begin(), picks.end(), [](auto& p) { return p != nullptr; });
    }

    std::vector<ThumbPtr> choose(double impact_time) const {
        const std::size_t n = options.times.size();
        if (picks_around_peak()) {
            // The frames that exist around the peak (one near the run's end lacks the later).
            std::vector<ThumbPtr> out;
            for (const ThumbPtr& p : picks)
                if (p && (out.empty() || out.back() != p)) out.push_back(p);
            return out;
        }
        const bool all_picked =
            picked_impact >= 0.0 &&
            std::all_of(picks.begin(), picks.end(), [](auto& p) { return p != nullptr; });
        // The run's impact time is the frames' one; allow for it being refined within a frame.
        if (impact_time >= 0.0 && all_picked &&
            std::abs(impact_time - picked_impact) <= 0.5 * dt + 1e-9) {
            return picks;
        }
        // Fallback: n frames evenly spaced over the run, from the thinned spread.
        std::vector<ThumbPtr> out;
        if (spread.empty()) return out;
        const double t0 = spread.front()->time;
        const double t1 = spread.back()->time;
        for (std::size_t k = 0; k < n; ++k) {
            const double target = n > 1 ? t0 + (t1 - t0) * k / (n - 1) : t1;
            ThumbPtr best;
            for (const ThumbPtr& s : spread) {
                if (!best || std::abs(s->time - target) < std::abs(best->time - target)) best = s;
            }
            if (out.empty() || out.back() != best) out.push_back(best);
        }
        return out;
    }
};

ContactSheet::ContactSheet(const ContactSheetOptions& options, int frame_width, int frame_height)
    : impl_(std::make_unique<Impl>()) {
    if (options.times.empty()) throw std::invalid_argument("contact sheet needs at least 1 time");
    if (options.thumb_width < 8) throw std::invalid_argument("contact sheet thumbnails too small");
    if (frame_width <= 0 || frame_height <= 0) {
        throw std::invalid_argument("contact sheet frame size must be positive");
    }
    Impl& m = *impl_;
    m.options = options;
    std::sort(m.options.times.begin(), m.options.times.end());
    m.frame_width = frame_width;
    m.frame_height = frame_height;
    m.thumb_width = std::min(options.thumb_width, frame_width);
    m.thumb_height = std::max(1, static_cast<int>(std::lround(static_cast<double>(m.thumb_width) *
                                                              frame_height / frame_width)));
    // The frames before the first target, and always the last 50 ms: a run's frames carry the
    // impact from the impact's own frame on (sim/run.cpp holds them until it is known), but
    // particle files written before 2026-12-25 learnt it half the averaging window later (10 ms
    // by default), when a frame at a target of 0 (or just after) had gone past; a re-render of
    // them (surge render) still needs those frames.
    m.history_span = std::max(0.0, -m.options.times.front()) + 0.05;
    m.picks.resize(m.options.times.size());
    // Area averaging: the right filter for shrinking, no aliasing of the disc edges.
    m.sws = sws_getContext(frame_width, frame_height, AV_PIX_FMT_RGB24, m.thumb_width,
                           m.thumb_height, AV_PIX_FMT_RGB24, SWS_AREA, nullptr, nullptr, nullptr);
    if (!m.sws) throw std::runtime_error("contact sheet: cannot create the image scaler");
}

ContactSheet::~ContactSheet() { sws_freeContext(impl_->sws); }

void ContactSheet::offer(double time, double impact_time, const Image& frame) {
    Impl& m = *impl_;
    if (frame.width != m.frame_width || frame.height != m.frame_height) {
        throw std::invalid_argument("contact sheet: frame size changed");
    }
    if (m.count > 0) m.dt = time - m.last_time;
    m.last_time = time;
    ThumbPtr thumb;  // made at most once, only if some set keeps this frame
    auto get = [&]() -> const ThumbPtr& {
        if (!thumb) thumb = m.make_thumb(time, frame);
        return thumb;
    };

    if (m.count % m.stride == 0) {
        m.spread.push_back(get());
        if (m.spread.size() > m.spread_cap()) {
            std::vector<ThumbPtr> kept;
            for (std::size_t i = 0; i < m.spread.size(); i += 2) kept.push_back(m.spread[i]);
            m.spread.swap(kept);
            m.stride *= 2;
        }
    }
    ++m.count;

    // Before the anchor is known, and always around a peak (which may still move), the last
    // history_span of frames is kept for the targets before the anchor.
    auto keep_history = [&]() {
        if (m.history_span <= 0.0) return;
        m.history.push_back(get());
        while (m.history.front()->time < time - m.history_span - 2.0 * m.dt) m.history.pop_front();
    };
    if (impact_time < 0.0) {
        keep_history();
        return;
    }
    if (m.peak_mode()) keep_history();
    if (m.picked_impact < 0.0 || (m.peak_mode() && impact_time != m.picked_impact)) {
        m.picked_impact = impact_time;
        std::fill(m.picks.begin(), m.picks.end(), nullptr);
        for (const ThumbPtr& h : m.history) m.consider(h);
        if (!m.peak_mode()) m.history.clear();
    }
    // Only make a thumbnail when this frame is near a target.
    for (double rel : m.options.times) {
        if (std::abs(time - (m.picked_impact + rel)) <= m.dt * 0.5 + 1e-9) {
            m.consider(get());
            break;
        }
    }
}

std::vector<double> ContactSheet::chosen_times(double impact_time) const {
    std::vector<double> out;
    for (const ThumbPtr& t : impl_->choose(impact_time)) out.push_back(t->time);
    return out;
}

std::size_t ContactSheet::held() const {
    const Impl& m = *impl_;
    std::vector<const Thumb*> all;
    for (const auto& t : m.history) all.push_back(t.get());
    for (const auto& t : m.picks) all.push_back(t.get());
    for (const auto& t : m.spread) all.push_back(t.get());
    std::sort(all.begin(), all.end());
    all.erase(std::unique(all.begin(), all.end()), all.end());
    return static_cast<std::size_t>(
        std::count_if(all.begin(), all.end(), [](const Thumb* t) { return t != nullptr; }));
}

Image ContactSheet::compose(double impact_time) const {
    const Impl& m = *impl_;
    const std::vector<ThumbPtr> chosen = m.choose(impact_time);
    if (chosen.empty()) throw std::runtime_error("contact sheet: no frames were rendered");
    const int n = static_cast<int>(chosen.size());
    // Rows of three (two for four pictures), in time order left to right, one row for three or
    // fewer: pictures large enough to read on a page, where one row of six made each a sixth
    // of its width.
    const int cols = n <= 3 ? n : (n == 4 ? 2 : 3);
    const int rows = (n + cols - 1) / cols;
    const int font = std::max(12, m.thumb_height / 12);
    const int gap = std::max(4, m.thumb_width / 48);
    const int label_h = font * 3 / 2 + gap;
    const int key_h = m.options.key.empty() ? 0 : label_h;
    const int cell_w = m.thumb_width + gap;
    const int cell_h = m.thumb_height + label_h + gap;
    Image sheet(cols * cell_w + gap, rows * cell_h + gap + key_h);
    std::fill(sheet.rgb.begin(), sheet.rgb.end(), 255);

    TextStyle style;
    style.font_px = font;

    // The key along the bottom: a square of each colour and its name.
    if (key_h > 0) {
        int x = gap;
        const int side = font;
        const int y0 = gap + (key_h - gap - side) / 2;
        for (const auto& entry : m.options.key) {
            for (int y = y0; y < y0 + side; ++y)
                for (int xx = x; xx < x + side && xx < sheet.width; ++xx) {
                    std::uint8_t* px = sheet.pixel(xx, y);
                    for (int c = 0; c < 3; ++c)
                        px[c] = static_cast<std::uint8_t>(
                            std::lround(255.0 * std::clamp(entry.rgb[c], 0.0, 1.0)));
                }
            x += side + gap;
            const TextSize size = text_size(entry.label, style);
            draw_text(sheet, x, y0 - (size.height - side) / 2, entry.label, style);
            x += size.width + 3 * gap;
        }
    }

    for (int i = 0; i < n; ++i) {
        const int col = i % cols;
        const int row = i / cols;  // row 0 at the top
        const int x0 = gap + col * cell_w;
        // Bottom-up rows: the top row of cells has the largest y.
        const int cell_bottom = sheet.height - (row + 1) * cell_h;
        const int img_y0 = cell_bottom + label_h;
        const Image& thumb = chosen[i]->image;
        paste(thumb, sheet, x0, img_y0);
        double label_impact = impact_time >= 0.0 ? impact_time : -1.0;
        if (m.picks_around_peak()) label_impact = m.picked_impact;
        const std::string str = time_label(chosen[i]->time, label_impact, m.peak_mode());
        const TextSize size = text_size(str, style);
        draw_text(sheet, x0 + (thumb.width - size.width) / 2, cell_bottom + gap, str, style);
    }
    return sheet;
}

}  // namespace surge::render

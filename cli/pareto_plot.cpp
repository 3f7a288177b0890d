// The chart follows render/load_plot.cpp: a vtkChartXY on a render::ChartCanvas
// (which keeps to the OSMesa-backed window; see chart_canvas.hpp).
#include "cli/pareto_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>

#ifdef SURGE_HAVE_RENDER
#include <vtkAutoInit.h>
#include <vtkAxis.h>
#include <vtkChartLegend.h>
#include <vtkChartXY.h>
#include <vtkContextActor.h>
#include <vtkContextScene.h>
#include <vtkDoubleArray.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkPlot.h>
#include <vtkPlotPoints.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkStringArray.h>
#include <vtkTable.h>
#include <vtkTextProperty.h>

#include "render/chart_canvas.hpp"
#include "render/png_writer.hpp"
#include "render/text_image.hpp"

// surge_render registers VTK's OpenGL object factories from its own files, but a static
// library only contributes the objects an executable references: one that draws this chart
// and never the load plot (surge_cli_tests) would get a vtkContextActor without an OpenGL
// device and crash in its first render. So this file registers what the chart needs itself.
VTK_MODULE_INIT(vtkRenderingOpenGL2);
VTK_MODULE_INIT(vtkRenderingContextOpenGL2);
VTK_MODULE_INIT(vtkRenderingFreeType);
#endif

namespace surge::cli {
namespace {

bool plottable(const ParetoPoint& p) {
    return std::isfinite(p.wall_time_s) && p.wall_time_s > 0 && std::isfinite(p.error) &&
           p.error > 0;
}

std::string g3(double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", v);
    return text;
}

// One chart's front, fastest first, and a key line for each: its number, run, wall time and
// error, and its values of the settings that differ among the chart's runs (named by their
// last part, "l0" for particles.l0, unless two of them would share it). A run that does not
// have a setting (a key of another group of the study) ran with its case's value: that counts
// as a value of its own, and the run's line leaves the setting out.
struct FrontKey {
    std::vector<const ParetoPoint*> points;
    std::vector<std::string> lines;
};

FrontKey front_key(const std::vector<const ParetoPoint*>& pts) {
    std::set<std::string> keys;
    for (const ParetoPoint* p : pts)
        for (const auto& kv : p->settings) keys.insert(kv.first);
    // The settings whose values differ, a run without one counting as a value of its own (the
    // case's, which the key does not know).
    std::vector<std::string> varying;
    for (const auto& k : keys) {
        std::set<std::string> values;
        for (const ParetoPoint* p : pts) {
            const auto it = p->settings.find(k);
            values.insert(it == p->settings.end() ? std::string(1, '\0') : it->second);
        }
        if (values.size() > 1) varying.push_back(k);
    }
    auto last_part = [](const std::string& k) { return k.substr(k.rfind('.') + 1); };
    std::map<std::string, int> uses;
    for (const auto& k : varying) ++uses[last_part(k)];
    FrontKey key;
    for (const ParetoPoint* p : pts)
        if (p->on_front) key.points.push_back(p);
    std::stable_sort(
        key.points.begin(), key.points.end(),
        [](const ParetoPoint* a, const ParetoPoint* b) { return a->wall_time_s < b->wall_time_s; });
    for (std::size_t i = 0; i < key.points.size(); ++i) {
        const ParetoPoint* p = key.points[i];
        std::string line = std::to_string(i + 1) + "  " + (p->run.empty() ? "run" : p->run) + ": " +
                           g3(p->wall_time_s) + " s, |error| " + g3(p->error);
        const char* sep = "; ";
        for (const auto& k : varying) {
            const auto it = p->settings.find(k);
            if (it == p->settings.end()) continue;  // the case's own value (another group's key)
            const std::string name = uses[last_part(k)] > 1 ? k : last_part(k);
            line += sep + name + " = " + it->second;
            sep = ", ";
        }
        key.lines.push_back(line);
    }
    return key;
}

}  // namespace

void mark_pareto_front(std::vector<ParetoPoint>& points) {
    std::map<std::string, std::vector<ParetoPoint*>> by_series;
    for (auto& p : points) {
        p.on_front = false;
        if (std::isfinite(p.wall_time_s) && std::isfinite(p.error))
            by_series[p.series].push_back(&p);
    }
    for (auto& [name, pts] : by_series) {
        // Fastest first (ties: most accurate first); a point is on the front when it is more
        // accurate than every faster one.
        std::sort(pts.begin(), pts.end(), [](const ParetoPoint* a, const ParetoPoint* b) {
            return a->wall_time_s != b->wall_time_s ? a->wall_time_s < b->wall_time_s
                                                    : a->error < b->error;
        });
        double best = std::numeric_limits<double>::infinity();
        for (ParetoPoint* p : pts) {
            if (p->error < best) {
                p->on_front = true;
                best = p->error;
            }
        }
    }
}

std::map<std::string, std::vector<std::string>> pareto_keys(
    const std::vector<ParetoPoint>& points) {
    std::map<std::string, std::vector<const ParetoPoint*>> by_series;
    for (const auto& p : points)
        if (plottable(p)) by_series[p.series].push_back(&p);
    std::map<std::string, std::vector<std::string>> keys;
    for (const auto& [name, pts] : by_series) keys[name] = front_key(pts).lines;
    return keys;
}

#ifdef SURGE_HAVE_RENDER
namespace {

// log10 of both, for the log axes below.
vtkSmartPointer<vtkTable> make_table(const std::vector<double>& x, const std::vector<double>& y) {
    auto table = vtkSmartPointer<vtkTable>::New();
    auto xs = vtkSmartPointer<vtkDoubleArray>::New();
    xs->SetName("wall_time");
    auto ys = vtkSmartPointer<vtkDoubleArray>::New();
    ys->SetName("error");
    table->AddColumn(xs);
    table->AddColumn(ys);
    table->SetNumberOfRows(static_cast<vtkIdType>(x.size()));
    for (std::size_t i = 0; i < x.size(); ++i) {
        table->SetValue(static_cast<vtkIdType>(i), 0, std::log10(x[i]));
        table->SetValue(static_cast<vtkIdType>(i), 1, std::log10(y[i]));
    }
    return table;
}

// A log axis drawn as a linear one over log10 values with its own ticks at 1, 2, 5 x 10^k:
// VTK's log scale spaces ticks linearly inside a decade, which crowds the labels of the short
// ranges a study spans. Padded so single points and points on the edge stay visible.
void log_axis(vtkAxis* axis, const char* title, double lo, double hi) {
    const double pad = 0.15;
    double l = std::log10(lo) - pad, h = std::log10(hi) + pad;
    if (h - l < 1.0) {  // at least one decade, so there are a few ticks
        const double mid = 0.5 * (l + h);
        l = mid - 0.5;
        h = mid + 0.5;
    }
    axis->SetBehavior(vtkAxis::FIXED);
    axis->SetRange(l, h);
    auto positions = vtkSmartPointer<vtkDoubleArray>::New();
    auto labels = vtkSmartPointer<vtkStringArray>::New();
    // Only decades when the range spans many, so labels never overlap.
    const bool many = h - l > 4.0;
    for (int k = static_cast<int>(std::floor(l)); k <= static_cast<int>(std::ceil(h)); ++k) {
        for (const double m : {1.0, 2.0, 5.0}) {
            if (many && m != 1.0) continue;
            const double v = std::log10(m) + k;
            if (v < l || v > h) continue;
            char text[32];
            std::snprintf(text, sizeof text, "%g", m * std::pow(10.0, k));
            positions->InsertNextValue(v);
            labels->InsertNextValue(text);
        }
    }
    axis->SetCustomTickPositions(positions, labels);
    axis->SetTitle(title);
    axis->GetTitleProperties()->SetFontSize(20);
    // VTK's embedded sans font draws '[' as '('; its serif font has the unit brackets.
    axis->GetTitleProperties()->SetFontFamilyToTimes();
    axis->GetTitleProperties()->BoldOff();
    axis->GetLabelProperties()->SetFontSize(16);
}

// One measure's points into a chart, in colour c.
void draw_series(vtkChartXY* chart, const std::string& name,
                 const std::vector<const ParetoPoint*>& pts, const unsigned char c[3],
                 bool legend) {
    std::vector<double> x, y, fx, fy;
    for (const ParetoPoint* p : pts) {
        x.push_back(p->wall_time_s);
        y.push_back(p->error);
        if (p->on_front) {
            fx.push_back(p->wall_time_s);
            fy.push_back(p->error);
        }
    }
    auto* all = vtkPlotPoints::SafeDownCast(chart->AddPlot(vtkChart::POINTS));
    all->SetInputData(make_table(x, y), 0, 1);
    all->SetColor(c[0], c[1], c[2], 160);
    all->SetMarkerStyle(vtkPlotPoints::CIRCLE);
    all->SetMarkerSize(9.0f);
    all->SetLabel(name);
    all->SetLegendVisibility(legend);
    if (fx.empty()) return;
    // The front is joined in order of wall time so it reads as a staircase of trade-offs.
    std::vector<std::size_t> order(fx.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](auto a, auto b) { return fx[a] < fx[b]; });
    std::vector<double> sx, sy;
    for (auto i : order) {
        sx.push_back(fx[i]);
        sy.push_back(fy[i]);
    }
    if (sx.size() >= 2) {  // VTK reports an error for a line of one point
        vtkPlot* line = chart->AddPlot(vtkChart::LINE);
        line->SetInputData(make_table(sx, sy), 0, 1);
        line->SetColor(c[0], c[1], c[2], 255);
        line->SetWidth(2.0f);
        line->SetLegendVisibility(false);
    }
    auto* front = vtkPlotPoints::SafeDownCast(chart->AddPlot(vtkChart::POINTS));
    front->SetInputData(make_table(sx, sy), 0, 1);
    front->SetColor(c[0], c[1], c[2], 255);
    front->SetMarkerStyle(vtkPlotPoints::DIAMOND);
    front->SetMarkerSize(16.0f);
    front->SetLabel(name + " (Pareto front)");
    front->SetLegendVisibility(legend);
}

struct Range {
    double tmin = std::numeric_limits<double>::infinity(), tmax = 0;
    double emin = std::numeric_limits<double>::infinity(), emax = 0;
    void add(const ParetoPoint& p) {
        tmin = std::min(tmin, p.wall_time_s);
        tmax = std::max(tmax, p.wall_time_s);
        emin = std::min(emin, p.error);
        emax = std::max(emax, p.error);
    }
};

void title_style(vtkChartXY* chart, const std::string& title, int font) {
    chart->SetTitle(title);
    chart->GetTitleProperties()->SetFontSize(font);
    chart->GetTitleProperties()->SetFontFamilyToTimes();
}

constexpr int kKeyLine = 19, kKeyFont = 14;

int key_height(std::size_t lines) {
    return lines == 0 ? 0 : static_cast<int>(lines) * kKeyLine + 8;
}

// Numbers the front's points on the rendered chart (its axes now placed) in `image`, whose
// bottom-left corner is the chart's.
void number_points(render::Image& image, vtkChartXY* chart, const FrontKey& key) {
    vtkAxis* ax = chart->GetAxis(vtkAxis::BOTTOM);
    vtkAxis* ay = chart->GetAxis(vtkAxis::LEFT);
    auto at = [](vtkAxis* a, double v, int c) {
        const float* p1 = a->GetPoint1();
        const float* p2 = a->GetPoint2();
        const double f = (v - a->GetMinimum()) / (a->GetMaximum() - a->GetMinimum());
        return static_cast<int>(std::lround(p1[c] + f * (p2[c] - p1[c])));
    };
    render::TextStyle style;
    style.font_px = 15;
    style.rgb[0] = style.rgb[1] = style.rgb[2] = 0.0;
    for (std::size_t i = 0; i < key.points.size(); ++i) {
        const ParetoPoint* p = key.points[i];
        render::draw_text(image, at(ax, std::log10(p->wall_time_s), 0) + 8,
                          at(ay, std::log10(p->error), 1) + 5, std::to_string(i + 1), style);
    }
}

render::TextStyle key_style() {
    render::TextStyle style;
    style.font_px = kKeyFont;
    style.serif = true;
    return style;
}

// The key's lines (wrap_key_lines) in the strip of `image` from row y_top down.
void draw_key(render::Image& image, int x0, int y_top, const std::vector<std::string>& lines) {
    for (std::size_t i = 0; i < lines.size(); ++i)
        render::draw_text(image, x0 + 12, y_top - static_cast<int>(i + 1) * kKeyLine, lines[i],
                          key_style());
}

}  // namespace

std::vector<std::string> wrap_key_lines(const std::vector<std::string>& lines, int width_px) {
    const render::TextStyle style = key_style();
    const int room = width_px - 24;
    auto fits = [&](const std::string& t) { return render::text_size(t, style).width <= room; };
    auto shortened = [&](std::string t) {
        while (t.size() > 8 && !fits(t)) t = t.substr(0, t.size() - 4) + "...";
        return t;
    };
    const std::string indent = "      ";
    std::vector<std::string> out;
    for (const std::string& line : lines) {
        if (fits(line)) {
            out.push_back(line);
            continue;
        }
        // Pieces ending at each "; " or ", " (the separator kept on the piece before).
        std::vector<std::string> pieces;
        std::size_t start = 0;
        for (std::size_t i = 0; i + 1 < line.size(); ++i)
            if ((line[i] == ';' || line[i] == ',') && line[i + 1] == ' ') {
                pieces.push_back(line.substr(start, i + 1 - start));
                start = i + 2;
            }
        pieces.push_back(line.substr(start));
        std::string current;
        for (const std::string& piece : pieces) {
            const std::string joined = current.empty() ? piece : current + " " + piece;
            if (current.empty() || fits(joined)) {
                current = joined;
                continue;
            }
            out.push_back(shortened(current));
            current = indent + piece;
        }
        out.push_back(shortened(current));
    }
    return out;
}

void write_pareto_plot(const std::string& path, const std::vector<ParetoPoint>& points,
                       const std::string& title, int left_out, int width, int height) {
    std::map<std::string, std::vector<const ParetoPoint*>> by_series;
    std::map<std::string, Range> ranges;
    Range all;
    for (const auto& p : points) {
        if (!plottable(p)) continue;
        by_series[p.series].push_back(&p);
        ranges[p.series].add(p);
        all.add(p);
    }
    static const unsigned char palette[][3] = {{10, 50, 150},  {200, 30, 30}, {20, 140, 60},
                                               {140, 60, 170}, {230, 140, 0}, {0, 0, 0}};
    const std::string note =
        left_out > 0 ? "; " + std::to_string(left_out) + " run(s) with no reference error not shown"
                     : std::string();

    if (by_series.size() <= 1) {
        if (by_series.empty()) {  // still a readable (empty) chart rather than no file
            all.tmin = 1;
            all.tmax = 10;
            all.emin = 1e-3;
            all.emax = 1;
        }
        FrontKey key;
        if (!by_series.empty()) key = front_key(by_series.begin()->second);
        const std::vector<std::string> key_lines = wrap_key_lines(key.lines, width);
        const int strip = key_height(key_lines.size());
        render::ChartCanvas canvas(width, height - strip);
        vtkChartXY* chart = canvas.chart();
        title_style(chart, (by_series.empty() ? title + " (no finite errors)" : title) + note, 22);
        chart->SetShowLegend(true);
        chart->GetLegend()->GetLabelProperties()->SetFontSize(16);
        chart->GetLegend()->GetLabelProperties()->SetFontFamilyToTimes();
        // Outside the plot area: the slow, inaccurate corner the legend would cover inside is
        // where a study's interesting outliers are.
        chart->GetLegend()->SetInline(false);
        chart->GetLegend()->SetHorizontalAlignment(vtkChartLegend::RIGHT);
        chart->GetLegend()->SetVerticalAlignment(vtkChartLegend::TOP);
        for (const auto& [name, pts] : by_series) draw_series(chart, name, pts, palette[0], true);
        log_axis(chart->GetAxis(vtkAxis::BOTTOM), "wall time [s]", all.tmin, all.tmax);
        log_axis(chart->GetAxis(vtkAxis::LEFT), "|error|", all.emin, all.emax);
        render::Image plot = canvas.image();
        number_points(plot, chart, key);
        render::Image image(width, height);
        std::fill(image.rgb.begin(), image.rgb.end(), 255);
        render::paste(plot, image, 0, strip);
        draw_key(image, 0, strip, key_lines);
        render::write_png(path, image, render::PngSpeed::Small);
        return;
    }

    // Panels, each with its own ranges and its front's key under it, in rows of three (two for
    // two or four), under a caption strip.
    const int n = static_cast<int>(by_series.size());
    const int cols = (n == 2 || n == 4) ? 2 : 3;
    const int rows = (n + cols - 1) / cols;
    constexpr int kPanelW = 600, kChartH = 420, kCaptionH = 44;
    std::map<std::string, FrontKey> keys;
    std::map<std::string, std::vector<std::string>> key_lines;
    std::size_t most = 0;
    for (const auto& [name, pts] : by_series) {
        keys[name] = front_key(pts);
        key_lines[name] = wrap_key_lines(keys[name].lines, kPanelW);
        most = std::max(most, key_lines[name].size());
    }
    const int strip = key_height(most), panel_h = kChartH + strip;
    render::Image sheet(cols * kPanelW, rows * panel_h + kCaptionH);
    std::fill(sheet.rgb.begin(), sheet.rgb.end(), 255);
    int k = 0;
    for (const auto& [name, pts] : by_series) {
        render::ChartCanvas canvas(kPanelW, kChartH);
        vtkChartXY* chart = canvas.chart();
        title_style(chart, name, 18);
        draw_series(chart, name, pts, palette[k % 6], false);
        const Range& r = ranges[name];
        log_axis(chart->GetAxis(vtkAxis::BOTTOM), "wall time [s]", r.tmin, r.tmax);
        log_axis(chart->GetAxis(vtkAxis::LEFT), "|error|", r.emin, r.emax);
        render::Image panel = canvas.image();
        number_points(panel, chart, keys[name]);
        const int col = k % cols, row = k / cols;                       // row 0 at the top
        const int x0 = col * kPanelW, y0 = (rows - 1 - row) * panel_h;  // bottom-up rows
        render::paste(panel, sheet, x0, y0 + strip);
        draw_key(sheet, x0, y0 + strip, key_lines[name]);
        ++k;
    }
    render::TextStyle style;
    style.font_px = 20;
    style.serif = true;
    const std::string caption = title +
                                ": wall time against |error|, a panel per case and error "
                                "measure; diamonds, joined and numbered: the Pareto front" +
                                note;
    const render::TextSize size = render::text_size(caption, style);
    render::draw_text(sheet, 12, rows * panel_h + (kCaptionH - size.height) / 2, caption, style);
    render::write_png(path, sheet, render::PngSpeed::Small);
}

#else

std::vector<std::string> wrap_key_lines(const std::vector<std::string>& lines, int) {
    return lines;
}

void write_pareto_plot(const std::string& path, const std::vector<ParetoPoint>&, const std::string&,
                       int, int, int) {
    throw std::runtime_error(path +
                             ": this surge was built without render/ "
                             "(SURGE_BUILD_RENDER=OFF), so it draws no charts");
}

#endif

}  // namespace surge::cli

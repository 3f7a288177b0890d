// The chart follows render/load_plot.cpp: a vtkChartXY on a render::ChartCanvas
// (which keeps to the OSMesa-backed window; see chart_canvas.hpp).
#include "cli/pareto_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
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

[[maybe_unused]] bool plottable(const ParetoPoint& p) {
    return std::isfinite(p.wall_time_s) && p.wall_time_s > 0 && std::isfinite(p.error) &&
           p.error > 0;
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

}  // namespace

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
        render::ChartCanvas canvas(width, height);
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
        canvas.write(path);
        return;
    }

    // Panels, each with its own ranges, in rows of three (two for two or four), under a
    // caption strip.
    const int n = static_cast<int>(by_series.size());
    const int cols = (n == 2 || n == 4) ? 2 : 3;
    const int rows = (n + cols - 1) / cols;
    constexpr int kPanelW = 600, kPanelH = 420, kCaptionH = 44;
    render::Image sheet(cols * kPanelW, rows * kPanelH + kCaptionH);
    std::fill(sheet.rgb.begin(), sheet.rgb.end(), 255);
    int k = 0;
    for (const auto& [name, pts] : by_series) {
        render::ChartCanvas canvas(kPanelW, kPanelH);
        vtkChartXY* chart = canvas.chart();
        title_style(chart, name, 18);
        draw_series(chart, name, pts, palette[k % 6], false);
        const Range& r = ranges[name];
        log_axis(chart->GetAxis(vtkAxis::BOTTOM), "wall time [s]", r.tmin, r.tmax);
        log_axis(chart->GetAxis(vtkAxis::LEFT), "|error|", r.emin, r.emax);
        const render::Image panel = canvas.image();
        const int col = k % cols, row = k / cols;                       // row 0 at the top
        const int x0 = col * kPanelW, y0 = (rows - 1 - row) * kPanelH;  // bottom-up rows
        for (int y = 0; y < panel.height && y0 + y < sheet.height; ++y)
            std::copy_n(panel.pixel(0, y), 3 * std::min(panel.width, sheet.width - x0),
                        sheet.pixel(x0, y0 + y));
        ++k;
    }
    render::TextStyle style;
    style.font_px = 20;
    style.serif = true;
    const std::string caption = title +
                                ": wall time against |error|, a panel per case and error "
                                "measure; diamonds, joined: the Pareto front" +
                                note;
    const render::TextSize size = render::text_size(caption, style);
    render::draw_text(sheet, 12, rows * kPanelH + (kCaptionH - size.height) / 2, caption, style);
    render::write_png(path, sheet, render::PngSpeed::Small);
}

#else

void write_pareto_plot(const std::string& path, const std::vector<ParetoPoint>&, const std::string&,
                       int, int, int) {
    throw std::runtime_error(path +
                             ": this surge was built without render/ "
                             "(SURGE_BUILD_RENDER=OFF), so it draws no charts");
}

#endif

}  // namespace surge::cli

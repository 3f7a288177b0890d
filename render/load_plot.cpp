// Load plot with vtkChartXY on an off-screen ChartCanvas (see chart_canvas.hpp for why not
// vtkContextView).
#include "render/load_plot.hpp"

#include <vtkAxis.h>
#include <vtkChartLegend.h>
#include <vtkChartXY.h>
#include <vtkContextActor.h>
#include <vtkContextScene.h>
#include <vtkDoubleArray.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkPen.h>
#include <vtkPlot.h>
#include <vtkPlotPoints.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkTable.h>
#include <vtkTextProperty.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "render/chart_canvas.hpp"

namespace surge::render {

namespace {

vtkSmartPointer<vtkTable> make_table(const std::vector<double>& x, const std::vector<double>& y,
                                     const char* y_name) {
    auto table = vtkSmartPointer<vtkTable>::New();
    auto xs = vtkSmartPointer<vtkDoubleArray>::New();
    xs->SetName("t");
    auto ys = vtkSmartPointer<vtkDoubleArray>::New();
    ys->SetName(y_name);
    table->AddColumn(xs);
    table->AddColumn(ys);
    const std::size_t n = std::min(x.size(), y.size());
    table->SetNumberOfRows(static_cast<vtkIdType>(n));
    for (std::size_t i = 0; i < n; ++i) {
        table->SetValue(static_cast<vtkIdType>(i), 0, x[i]);
        table->SetValue(static_cast<vtkIdType>(i), 1, y[i]);
    }
    return table;
}

void style_axis(vtkAxis* axis, const char* title, double scale) {
    axis->SetTitle(title);
    axis->GetTitleProperties()->SetFontSize(static_cast<int>(20 * scale));
    // VTK's embedded sans font draws '[' as '('; its serif font has the unit brackets.
    axis->GetTitleProperties()->SetFontFamilyToTimes();
    axis->GetTitleProperties()->BoldOff();
    axis->GetLabelProperties()->SetFontSize(static_cast<int>(16 * scale));
}

}  // namespace

void write_load_plot(const std::string& path, const sim::RunRecord& record,
                     const LoadPlotOptions& options) {
    if (options.width < 16 || options.height < 16) {
        throw std::runtime_error("load plot size must be at least 16x16 pixels");
    }
    const bool has_impact = record.impact_time >= 0.0;
    const double t0 = has_impact ? record.impact_time : 0.0;
    std::vector<double> t(record.t.size());
    for (std::size_t i = 0; i < t.size(); ++i) t[i] = record.t[i] - t0;

    {
        ChartCanvas canvas(options.width, options.height);
        vtkChartXY* chart = canvas.chart();
        // Text scales with the plot height (1 at 700 px) but stays legible in small plots.
        const double scale = std::max(options.height / 700.0, 0.6);
        if (!options.title.empty()) {
            std::string title = options.title;
            if (has_impact && options.impact_threshold_N >= 0.0) {
                char buf[128];
                std::snprintf(buf, sizeof buf, ": impact at %.3f s (the average first above %g N)",
                              record.impact_time, options.impact_threshold_N);
                title += buf;
            }
            chart->SetTitle(title);
            chart->GetTitleProperties()->SetFontSize(static_cast<int>(22 * scale));
            chart->GetTitleProperties()->SetFontFamilyToTimes();
        }
        style_axis(chart->GetAxis(vtkAxis::BOTTOM),
                   has_impact ? "time after impact [s]" : "time [s]", scale);
        style_axis(chart->GetAxis(vtkAxis::LEFT), "load [N]", scale);
        chart->SetShowLegend(true);
        chart->GetLegend()->GetLabelProperties()->SetFontSize(static_cast<int>(16 * scale));
        chart->GetLegend()->GetLabelProperties()->SetFontFamilyToTimes();

        // vtkChartXY keeps the tables alive through the plots.
        if (!t.empty()) {
            // A record of one sample (a run stopped at its first step) is a point: VTK draws
            // no line through fewer than two, and says so on stderr.
            const int kind = t.size() >= 2 ? vtkChart::LINE : vtkChart::POINTS;
            vtkPlot* raw = chart->AddPlot(kind);
            raw->SetInputData(make_table(t, record.load, "load"), 0, 1);
            raw->SetColor(150, 180, 220, 255);
            raw->SetWidth(1.0f);
            raw->SetLabel(options.samples_label);
            vtkPlot* avg = chart->AddPlot(kind);
            avg->SetInputData(make_table(t, record.load_avg, "load_avg"), 0, 1);
            avg->SetColor(10, 50, 150, 255);
            avg->SetWidth(3.0f);
            avg->SetLabel(options.average_label);
        }
        // One plot per marker so each gets its own legend entry with its label.
        static const unsigned char palette[][3] = {
            {200, 30, 30}, {20, 140, 60}, {140, 60, 170}, {230, 140, 0}, {0, 0, 0}};
        const int markers[] = {vtkPlotPoints::CROSS, vtkPlotPoints::CIRCLE, vtkPlotPoints::DIAMOND,
                               vtkPlotPoints::SQUARE, vtkPlotPoints::PLUS};
        // The time axis's extent, for the levels drawn across it.
        double t_lo = 0.0, t_hi = 1.0;
        if (!t.empty()) {
            t_lo = t.front();
            t_hi = t.back();
        }
        for (std::size_t k = 0; k < options.markers.size(); ++k) {
            const ReferencePoint& r = options.markers[k];
            const unsigned char* c = palette[k % 5];
            if (r.level) {
                vtkPlot* line = chart->AddPlot(vtkChart::LINE);
                line->SetInputData(make_table({t_lo, t_hi}, {r.value, r.value}, "level"), 0, 1);
                line->SetColor(c[0], c[1], c[2], 255);
                line->SetWidth(2.0f);
                line->GetPen()->SetLineType(vtkPen::DASH_LINE);
                line->SetLabel(r.label);
                continue;
            }
            auto* points = vtkPlotPoints::SafeDownCast(chart->AddPlot(vtkChart::POINTS));
            // NaN time: "at the end of the run" (a final value known before the run's impact).
            const double t_mark = std::isnan(r.t) && !record.t.empty() ? record.t.back() - t0 : r.t;
            points->SetInputData(make_table({t_mark}, {r.value}, "marker"), 0, 1);
            points->SetColor(c[0], c[1], c[2], 255);
            points->SetMarkerStyle(markers[k % 5]);
            points->SetMarkerSize(static_cast<float>(14 * scale));
            points->SetWidth(2.0f);
            points->SetLabel(r.label);
        }
        // The run's own figures: its peak on the average, and the still water it should
        // settle to (the water alone, and with the bodies' whole weight where that differs).
        std::vector<double> levels_drawn;
        if (options.mark_run && !t.empty()) {
            auto level = [&](double v, const std::string& label) {
                if (!std::isfinite(v) || v <= 0.0) return;
                vtkPlot* line = chart->AddPlot(vtkChart::LINE);
                line->SetInputData(make_table({t_lo, t_hi}, {v, v}, "still"), 0, 1);
                line->SetColor(90, 90, 90, 255);
                line->SetWidth(2.0f);
                line->GetPen()->SetLineType(vtkPen::DASH_DOT_LINE);
                line->SetLabel(label);
                levels_drawn.push_back(v);
            };
            char buf[96];
            const double lo = record.still_water_N, hi = record.still_water_with_bodies_N;
            // One decimal, as the paper's loads; a load under 1 N (a small tank) with two
            // significant digits, so its label is not read as another level.
            std::snprintf(
                buf, sizeof buf,
                lo < 1.0 ? "still water (analytic) %.2g N" : "still water (analytic) %.1f N", lo);
            level(lo, buf);
            if (std::isfinite(hi) && std::isfinite(lo) && hi > 1.01 * lo) {
                std::snprintf(buf, sizeof buf, "still water with the bodies' weight %.1f N", hi);
                level(hi, buf);
            }
            if (record.peak_time >= 0.0 && !record.load_avg.empty()) {
                std::size_t at = 0;
                for (std::size_t i = 0; i < record.t.size(); ++i)
                    if (std::abs(record.t[i] - record.peak_time) <
                        std::abs(record.t[at] - record.peak_time))
                        at = i;
                if (at < record.load_avg.size()) {
                    auto* points = vtkPlotPoints::SafeDownCast(chart->AddPlot(vtkChart::POINTS));
                    points->SetInputData(
                        make_table({record.t[at] - t0}, {record.load_avg[at]}, "peak"), 0, 1);
                    points->SetColor(10, 50, 150, 255);
                    points->SetMarkerStyle(vtkPlotPoints::DIAMOND);
                    points->SetMarkerSize(static_cast<float>(14 * scale));
                    std::snprintf(buf, sizeof buf, "this run: peak %.1f N, %.2f s after impact",
                                  record.load_avg[at], record.t[at] - t0);
                    points->SetLabel(has_impact ? buf : "this run: peak");
                }
            }
        }
        // The time axis 3 % past the run's end, so a marker there is drawn whole.
        {
            vtkAxis* x = chart->GetAxis(vtkAxis::BOTTOM);
            x->SetBehavior(vtkAxis::FIXED);
            const double span = t_hi > t_lo ? t_hi - t_lo : 1.0;
            x->SetRange(t_lo, t_hi + 0.03 * span);
        }
        // The load axis from 0 (or the lowest load) to 8 % above the largest of the loads and
        // the paper's markers, so a marker at the top is drawn whole (VTK's automatic range
        // ends at the largest value: a paper peak of 16 N above a run's 11 N was cut in half).
        // A load that stays ~0 (a flow that never reached the wall, round-off of a few 1e-9 N)
        // gets a 0-1 N axis instead of VTK's automatic +-1e-7 N.
        double largest = 0.0, lowest = 0.0;
        for (double v : record.load) {
            largest = std::max(largest, v);
            lowest = std::min(lowest, v);
        }
        for (const auto& r : options.markers) largest = std::max(largest, r.value);
        for (double v : levels_drawn) largest = std::max(largest, v);
        // Above that, room for the legend (top right), so that it covers no data: its entries
        // take ~21 px each at scale 1 of the plot area's ~85 % of the height.
        const int entries = (t.empty() ? 0 : 2) + static_cast<int>(options.markers.size()) +
                            static_cast<int>(levels_drawn.size()) +
                            (options.mark_run && record.peak_time >= 0.0 ? 1 : 0);
        const double legend =
            std::min(0.45, (21.0 * entries + 16.0) * scale / (0.85 * options.height));
        vtkAxis* y = chart->GetAxis(vtkAxis::LEFT);
        y->SetBehavior(vtkAxis::FIXED);
        if (largest - lowest < 1e-6) {
            y->SetRange(0.0, 1.0);
        } else {
            const double pad = 0.08 * (largest - lowest);
            const double bottom = lowest < 0.0 ? lowest - pad : 0.0;
            const double top = largest + pad;
            y->SetRange(bottom, bottom + (top - bottom) / (1.0 - legend));
        }
        canvas.write(path);
    }
}

void write_load_overlay(const std::string& path, const std::vector<LoadCurve>& curves,
                        const std::string& title, int width, int height) {
    if (width < 16 || height < 16)
        throw std::runtime_error("load plot size must be at least 16x16 pixels");
    ChartCanvas canvas(width, height);
    vtkChartXY* chart = canvas.chart();
    const double scale = std::max(height / 700.0, 0.6);
    if (!title.empty()) {
        chart->SetTitle(title);
        chart->GetTitleProperties()->SetFontSize(static_cast<int>(22 * scale));
        chart->GetTitleProperties()->SetFontFamilyToTimes();
    }
    style_axis(chart->GetAxis(vtkAxis::BOTTOM), "time after impact [s]", scale);
    style_axis(chart->GetAxis(vtkAxis::LEFT), "load [N]", scale);
    chart->SetShowLegend(true);
    chart->GetLegend()->GetLabelProperties()->SetFontSize(static_cast<int>(16 * scale));
    chart->GetLegend()->GetLabelProperties()->SetFontFamilyToTimes();
    // Distinct on white and for the common colour-vision deficiencies (Okabe & Ito 2008),
    // ordered so that neighbours in the legend differ most; the two that resemble an earlier
    // one (sky blue, orange) are dashed, and past seven the colours come again dashed.
    static const unsigned char palette[][3] = {{0, 114, 178}, {213, 94, 0},    {0, 158, 115},
                                               {0, 0, 0},     {204, 121, 167}, {86, 180, 233},
                                               {230, 159, 0}};
    constexpr std::size_t kColours = 7;
    double largest = 0.0, t_end = 0.0;
    for (std::size_t k = 0; k < curves.size(); ++k) {
        const LoadCurve& c = curves[k];
        if (c.t.empty()) continue;
        vtkPlot* line = chart->AddPlot(c.t.size() >= 2 ? vtkChart::LINE : vtkChart::POINTS);
        line->SetInputData(make_table(c.t, c.load, "load_avg"), 0, 1);
        const unsigned char* rgb = palette[k % kColours];
        line->SetColor(rgb[0], rgb[1], rgb[2], 255);
        line->SetWidth(2.5f);
        if (k % kColours >= 5 || k >= kColours) line->GetPen()->SetLineType(vtkPen::DASH_LINE);
        line->SetLabel(c.label);
        for (std::size_t i = 0; i < c.load.size() && i < c.t.size(); ++i)
            if (std::isfinite(c.load[i]) && c.t[i] >= 0.0) largest = std::max(largest, c.load[i]);
        t_end = std::max(t_end, c.t.back());
    }
    // From the impacts on, as the title says: before them every curve lies near 0.
    vtkAxis* x = chart->GetAxis(vtkAxis::BOTTOM);
    x->SetBehavior(vtkAxis::FIXED);
    x->SetRange(0.0, t_end > 0.0 ? 1.02 * t_end : 1.0);
    vtkAxis* y = chart->GetAxis(vtkAxis::LEFT);
    y->SetBehavior(vtkAxis::FIXED);
    y->SetRange(0.0, largest > 1e-6 ? 1.08 * largest : 1.0);
    canvas.write(path);
}

}  // namespace surge::render

// Load plot with vtkChartXY on an off-screen ChartCanvas (see chart_canvas.hpp for why not
// vtkContextView).
#include "render/load_plot.hpp"

#include <cmath>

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
#include <stdexcept>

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
            chart->SetTitle(options.title);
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
            vtkPlot* raw = chart->AddPlot(vtkChart::LINE);
            raw->SetInputData(make_table(t, record.load, "load"), 0, 1);
            raw->SetColor(150, 180, 220, 255);
            raw->SetWidth(1.0f);
            raw->SetLabel(options.samples_label);
            vtkPlot* avg = chart->AddPlot(vtkChart::LINE);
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
        vtkAxis* y = chart->GetAxis(vtkAxis::LEFT);
        y->SetBehavior(vtkAxis::FIXED);
        if (largest - lowest < 1e-6) {
            y->SetRange(0.0, 1.0);
        } else {
            const double pad = 0.08 * (largest - lowest);
            y->SetRange(lowest < 0.0 ? lowest - pad : 0.0, largest + pad);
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
    // Distinct on white and for the common colour-vision deficiencies (Okabe & Ito 2008).
    static const unsigned char palette[][3] = {{0, 114, 178},   {213, 94, 0},   {0, 158, 115},
                                               {204, 121, 167}, {86, 180, 233}, {230, 159, 0},
                                               {0, 0, 0},       {240, 228, 66}};
    double largest = 0.0;
    for (std::size_t k = 0; k < curves.size(); ++k) {
        const LoadCurve& c = curves[k];
        if (c.t.empty()) continue;
        vtkPlot* line = chart->AddPlot(vtkChart::LINE);
        line->SetInputData(make_table(c.t, c.load, "load_avg"), 0, 1);
        const unsigned char* rgb = palette[k % 8];
        line->SetColor(rgb[0], rgb[1], rgb[2], 255);
        line->SetWidth(2.5f);
        if (k >= 8) line->GetPen()->SetLineType(vtkPen::DASH_LINE);  // the colours again
        line->SetLabel(c.label);
        for (double v : c.load)
            if (std::isfinite(v)) largest = std::max(largest, v);
    }
    vtkAxis* y = chart->GetAxis(vtkAxis::LEFT);
    y->SetBehavior(vtkAxis::FIXED);
    y->SetRange(0.0, largest > 1e-6 ? 1.08 * largest : 1.0);
    canvas.write(path);
}

}  // namespace surge::render

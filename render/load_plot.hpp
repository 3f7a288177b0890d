#pragma once
// load.png: the wall load against time after impact, drawn like the paper's load figures (raw
// load thin and light, the 11-sample moving average bold), with optional reference values
// (e.g. the paper's peak and final loads) so a run can be judged at a glance.
#include <string>
#include <utility>
#include <vector>

#include "sim/frame.hpp"

namespace surge::render {

// A reference value to mark, e.g. {"paper: peak", 1.8, 16.0}. t is on the plot's time axis:
// seconds after impact, or absolute seconds when the run has no impact.
struct ReferencePoint {
    std::string label;
    double t = 0.0;      // [s], on the plot's time axis (after impact); NaN: the run's end
    double value = 0.0;  // [N]
    // A value the reference gives without a time (the paper's "peak about 20 N"): a dashed
    // level across the plot instead of a point; t is then not used.
    bool level = false;
};

struct LoadPlotOptions {
    int width = 1200;  // [px]
    int height = 700;
    std::string title;  // e.g. the case name; empty for none
    std::vector<ReferencePoint> markers;
    // Legend entries of the two curves: the load samples and their moving average.
    std::string samples_label = "load";
    std::string average_label = "11-sample average";
    // The impact's definition, said in the title with the impact time ("impact at 2.780 s:
    // the average first above 0.5 N"); < 0: not said.
    double impact_threshold_N = -1.0;
    // The run's own figures beside the references: its peak (a point on the average) and the
    // analytic still-water load(s) of the record (dashed grey levels).
    bool mark_run = true;
};

// Renders the chart off-screen (its own OSMesa context, created and destroyed here, on the
// calling thread) and writes it as PNG. Throws std::runtime_error when it can't.
void write_load_plot(const std::string& path, const sim::RunRecord& record,
                     const LoadPlotOptions& options = {});

// One run's averaged load for the overlay: t on the plot's axis (seconds after its impact).
struct LoadCurve {
    std::string label;
    std::vector<double> t, load;
};

// loads.png of a report: several runs' averaged loads after their impacts on one chart, a
// colour each (the paper compares its models this way, Figs. 14-24). Throws like
// write_load_plot.
void write_load_overlay(const std::string& path, const std::vector<LoadCurve>& curves,
                        const std::string& title, int width = 1200, int height = 700);

}  // namespace surge::render

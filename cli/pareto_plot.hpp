#pragma once
// pareto.png of `surge bench`: wall time against |error| on log-log axes, one colour per error
// measure (they are not comparable with each other), with each measure's Pareto front (no run
// both faster and more accurate) joined by a line and drawn larger.
#include <string>
#include <vector>

namespace surge::cli {

struct ParetoPoint {
    std::string series;  // error measure name
    double wall_time_s;
    double error;  // |error|; points with a non-positive or non-finite value are left out
    bool on_front;
};

// Marks on_front for every point: per series, the points not dominated in (wall time, error).
void mark_pareto_front(std::vector<ParetoPoint>& points);

// Renders the chart off-screen (render/'s OSMesa context) and writes a PNG. Throws
// std::runtime_error; without render/ in the build it throws saying so.
void write_pareto_plot(const std::string& path, const std::vector<ParetoPoint>& points,
                       const std::string& title, int width = 1200, int height = 700);

}  // namespace surge::cli

#pragma once
// pareto.png of `surge bench`: wall time against |error| on log-log axes, one panel per case
// and error measure (they are not comparable with each other, and one axis over all of them
// squashed each into a corner), with each one's Pareto front (no run both faster and more
// accurate) joined by a line and drawn larger; a caption strip says what is shown and how many
// runs had no reference error to show. One measure: a single chart. The front's points are
// numbered, and a key under each chart names each one's run, its time and error, and the
// settings that tell it from the chart's other runs, so the plot is read without the table.
#include <map>
#include <string>
#include <vector>

namespace surge::cli {

struct ParetoPoint {
    std::string series;  // error measure name
    double wall_time_s;
    double error;  // |error|; points with a non-positive or non-finite value are left out
    bool on_front;
    std::string run = {};                              // its name in results.csv (the key)
    std::map<std::string, std::string> settings = {};  // its grid values, key -> value
};

// Marks on_front for every point: per series, the points not dominated in (wall time, error).
void mark_pareto_front(std::vector<ParetoPoint>& points);

// The key under each measure's chart, by measure: a line per point of its front, fastest
// first, "1  <run>: <wall time> s, |error| <e>; <setting> = <value>, ..." with the run's
// settings whose values differ among that measure's runs (named by their last part, "l0" for
// particles.l0, unless two of them share it). Points that cannot be plotted are left out, as in the
// chart.
std::map<std::string, std::vector<std::string>> pareto_keys(const std::vector<ParetoPoint>& points);

// The key's lines as drawn under a chart `width_px` wide: a line too long is broken after one
// of its "; " or ", " and goes on indented on the next, and only a single setting wider than
// the chart is shortened with "...". Needs render/ (the text is measured as drawn); without it
// the lines come back as they are.
std::vector<std::string> wrap_key_lines(const std::vector<std::string>& lines, int width_px);

// Renders the chart off-screen (render/'s OSMesa context) and writes a PNG: width x height for
// one measure, panels of 600 x 420 for several. left_out: runs with no reference error (said in
// the caption). Throws std::runtime_error; without render/ in the build it throws saying so.
void write_pareto_plot(const std::string& path, const std::vector<ParetoPoint>& points,
                       const std::string& title, int left_out = 0, int width = 1200,
                       int height = 700);

}  // namespace surge::cli

#pragma once
// The paper's comparisons between its debris cases (Beppu et al. 2011, Sec. 4.2-4.6), judged
// on a set of runs: the orderings it reports in words, turned into checks on each run's load
// figures and surge measures (summary.json). `surge report` prints them under its table; the
// slow regression test (tests/sim/test_paper_cases.cpp) prints them for its short flume.
//
//   80 > 20 > 100      80 bodies give the largest peak, then 20, then 100 (Sec. 4.6):
//                      debris_surge's peak > debris_20's > debris_100's.
//   rise with friction the rise is far shorter with floor friction than without (Sec. 4.4-4.5
//                      against 4.2-4.3): the longest rise of debris_surge and
//                      debris_floor_friction under the shortest of debris_original and
//                      debris_collision (the runs of either group that are there).
//   front share        the front concentration of bodies is highest with both contact models
//                      (Sec. 4.5): debris_surge's share of bodies in the leading 0.3 m above
//                      every other contact model's (a tie is not "highest").
//   original ~20 N     the original model's peak is about 20 N (Sec. 4.2): within 30 %.
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace surge::sim {

// One run's figures (NaN: the run has none, e.g. no impact).
struct OrderingFigures {
    double peak_N = std::numeric_limits<double>::quiet_NaN();
    double rise_s = std::numeric_limits<double>::quiet_NaN();
    double front_share = std::numeric_limits<double>::quiet_NaN();
};

// A run's figures from its summary.json values: a run whose flow never reached the wall
// (impact < 0) has no peak, rise or front share, and a rise < 0 is none.
OrderingFigures ordering_figures(double impact_s, double peak_N, double rise_s, double front_share);

struct OrderingVerdict {
    std::string claim;    // the paper's words, with its section
    std::string ours;     // the figures compared, e.g. "80: 30.8 N, 20: 25.8 N, 100: 28.3 N"
    bool judged = false;  // false: a run it needs is missing (`ours` says which)
    bool holds = false;
};

// debris_surge, debris_original, debris_collision, debris_floor_friction, debris_20, debris_100.
bool is_paper_debris_case(const std::string& name);

// runs: case name (debris_surge, debris_original, debris_collision, debris_floor_friction,
// debris_20, debris_100) -> its figures; other names are ignored. One verdict per ordering,
// always four, in the order above.
std::vector<OrderingVerdict> paper_orderings(const std::map<std::string, OrderingFigures>& runs);

}  // namespace surge::sim

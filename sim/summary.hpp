#pragma once
// summary.json's parts (README.md, "Outputs"), each built from what the run ended with; the
// run loop (run.cpp, run_case) puts them together in the file's order and writes it. Also the
// time series files load.csv and probes.csv. Internal to surge_sim (nlohmann_json is private).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sim/frame.hpp"
#include "sim/params.hpp"
#include "sim/probes.hpp"
#include "sim/scene.hpp"
#include "sim/solver.hpp"
#include "sim/stage_timer.hpp"

namespace surge::sim {

using Json = nlohmann::ordered_json;

// Numbers in the CSV files: 9 significant digits.
std::string fmt(double v);

// load.csv (t_s, load_N, load_avg_N) and, for a case with probes, probes.csv (t_s, then one
// column per probe, its name with the unit appended). Returns the files written, relative to
// `out`; throws std::runtime_error naming the file that could not be written.
std::vector<std::string> write_records(const std::string& out, const RunRecord& rec,
                                       const std::vector<PointProbe>& probes,
                                       const std::vector<std::vector<double>>& probe_values);

// "stages_s" (every solver stage, 0 when skipped, then the sinks' stages as totals over the
// frames they had), "sink_ms_per_frame", "stages_run" and "stages_skipped", added to j.
void add_stages(Json& j, const Solver& solver, const StageTimer& out_timer,
                const std::vector<FrameSink*>& sinks, int frames_sent);

// "solver": CG iterations, the PPE's size, neighbour rebuilds, collisions, dt, speed.
Json solver_summary(const SolverStats& st, const Params& P, double simulated_time);

// "dem": bodies, contact models, sub-steps, contacts (a run with bodies).
Json dem_summary(const Solver& solver, const Scene& scene, const Params& P);

// "load": the load probe's settings and the figures of the averaged load.
Json load_summary(const Params& P, const LoadFigures& lf, std::size_t samples,
                  bool includes_body_contact);

// Largest distance of a body's member from where the body's centre and angle put it, over l0
// (0 up to round-off: the shape is restored every step, paper eq. 13).
double body_shape_error_over_l0(const Scene& scene, double l0);

}  // namespace surge::sim

#pragma once
// summary.json's parts (README.md, "Outputs"), each built from what the run ended with; the
// run loop (run.cpp, run_case) puts them together in the file's order and writes it. Also the
// time series files load.csv and probes.csv. Internal to surge_sim (nlohmann_json is private).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sim/deposit.hpp"
#include "sim/frame.hpp"
#include "sim/params.hpp"
#include "sim/probes.hpp"
#include "sim/scene.hpp"
#include "sim/solver.hpp"
#include "sim/stage_timer.hpp"
#include "sim/thread_tuner.hpp"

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

// "load": the load probe's settings, the figures of the averaged load and the still-water
// loads to compare the final load with (null where the case has none).
Json load_summary(const Params& P, const LoadFigures& lf, std::size_t samples,
                  bool includes_body_contact, const StillWaterLoad& still);

// "parallel": the steps each team size ran, the trials and the team kept (parallel.adapt_threads).
Json parallel_summary(const ThreadTuner::Stats& ts);

// "surge": the surge measures at the impact time (paper Sec. 4's words as numbers).
Json surge_summary(double impact_time, const SurgeMeasures& s, double rise_time);

// "paper": the figures and notes the case quotes from the paper (render.reference_*,
// case.paper_notes); null when it quotes none.
Json paper_summary(const Params& P);

// "deposit": whether the settled deposit was reused from its checkpoint, and its settling.
Json deposit_summary(const DepositInfo& d);

// One instability survived by going back to a checkpoint with a smaller time step.
struct RetryRecord {
    double time;  // when the instability was detected [s]
    std::int64_t step;
    std::string quantity, message;
    double restart_time;           // the checkpoint's time [s]
    std::int64_t steps_discarded;  // steps between the checkpoint and the instability
    double dt_scale;               // time-step factor from then on
};

// What "stability" reports of a run.
struct StabilityRecord {
    bool completed = false;
    std::vector<RetryRecord> retries;
    std::vector<std::string> events;  // every instability message, survived or not
    std::string failed_quantity;      // when it stopped
    bool has_checkpoint = false;      // a last checkpoint exists (not when the settling failed)
    bool checkpoint_written = false;  // checkpoint/last.csv was written
    bool has_bodies = false;
    double checkpoint_time = 0;  // [s]
    std::int64_t checkpoint_step = 0;
    double dt_scale = 1;
    double body_shape_error_over_l0 = 0;
};

// "stability": on_instability, the outcome, the retries, the stop's checkpoint, the events and
// the bodies' rigidity at the end.
Json stability_summary(const Params& P, const StabilityRecord& r);

// Largest distance of a body's member from where the body's centre and angle put it, over l0
// (0 up to round-off: the shape is restored every step, paper eq. 13).
double body_shape_error_over_l0(const Scene& scene, double l0);

}  // namespace surge::sim

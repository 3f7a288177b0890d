#pragma once
// The run loop: case -> scene -> solver steps -> every output interval an immutable Frame to the
// sinks -> at the end load.csv, probes.csv and summary.json (the output contract: README.md,
// "Outputs").
// At every output frame the loop keeps an in-memory checkpoint of the whole state (and of how
// far the records had got), the last two of them. When the solver reports an instability, the
// run either stops and writes the newer one, the state at the last output frame, to
// checkpoint/last.csv (stability.on_instability = "stop"), or goes back to the older one, a
// frame earlier, halves the time step and goes on ("reduce_dt", at most stability.max_retries
// times); the records after that checkpoint are dropped, so load.csv and probes.csv keep
// strictly increasing times and no frame is sent to the sinks twice.
#include <csignal>
#include <string>
#include <vector>

#include "sim/case_file.hpp"
#include "sim/frame.hpp"

namespace surge::sim {

struct RunOptions {
    std::string out_dir;
    int threads = 1;
    double end_time = -1;  // < 0: the case's time.end
    // The case's own time.end when end_time (--end-time) replaced it, for summary.json: a run
    // cut short says so. < 0: not replaced.
    double case_end_time = -1;
    bool progress = false;  // progress bar on stderr
    bool fresh = false;     // ignore a cached settled deposit
    // Set (by a signal handler) to stop the run between two steps: run_case then returns at
    // once with `interrupted`, finishing no sink and writing no file.
    const volatile std::sig_atomic_t* stop = nullptr;
};

struct RunResult {
    bool completed = false;   // reached the end time
    bool interrupted = false;  // stopped by RunOptions::stop; nothing was written
    bool interrupted_settling = false;  // ... while the deposit settled (nothing cached)
    double time = 0;           // simulated time reached [s]
    bool outputs_ok = true;   // every requested output written
    std::string message;      // instability diagnostic or output failure
    int retries = 0;              // instabilities survived by going back with a smaller dt
    double dt_scale = 1.0;        // the time-step factor at the end (0.5^retries)
    std::string checkpoint_path;  // checkpoint/last.csv when the run stopped unstable
};

// Runs the case. Writes load.csv, probes.csv (when the case has probes) and summary.json into
// opts.out_dir, which must exist. Sinks get every frame; their timings go into the summary.
RunResult run_case(const Case& c, const RunOptions& opts,
                   const std::vector<FrameSink*>& sinks);

// Writes `content` to `path` through a temporary file and a rename, so a reader never sees a
// half-written file and an earlier complete file survives a failed write.
void write_file_atomic(const std::string& path, const std::string& content);

}  // namespace surge::sim

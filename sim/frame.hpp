#pragma once
// The only thing the simulation hands to outputs: an immutable snapshot per output interval.
// Sinks (renderer, video, particle files, progress) implement FrameSink; the solver never knows
// what a sink does with a frame. Frames are shared read-only between the step loop and sinks
// that run on their own thread.
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "sim/particles.hpp"
#include "sim/vec.hpp"

namespace surge::sim {

struct Frame {
    std::int64_t step = 0;
    int index = 0;            // output frame number, 0-based
    double time = 0.0;        // simulated time [s]
    double load = 0.0;        // current wall load [N] (raw)
    double load_avg = 0.0;    // centred moving average at the frame's sample, as load.csv [N]
    double impact_time = -1;  // [s], < 0 in the frames before the impact
    // [s] the sample of the largest averaged load since the impact, as far as the run has
    // judged it (the centred average is known window / 2 samples late); < 0 before the impact.
    // It moves while the load climbs; the contact sheet around the peak follows it.
    double peak_time = -1;
    // Particles in the flume frame (x along the bed, y normal to it).
    std::vector<Vec> x;
    std::vector<Vec> v;
    std::vector<float> p;
    std::vector<Kind> kind;
    std::vector<std::int32_t> body;
};

// Static description of the scene that renderers need once (does not change during a run).
struct SceneInfo {
    std::string case_name;
    double l0 = 0.0;             // particle diameter [m]
    double slope_rad = 0.0;      // bed slope; lab frame = flume frame rotated by -slope
    Vec domain_min = Vec::Zero();  // bounding box of all particles at start, flume frame [m]
    Vec domain_max = Vec::Zero();
    double meter_x = 0.0;        // x of the force-meter wall face, flume frame [m] (0 if none)
    int body_count = 0;
};

// Time series a sink may want at the end (load plot, summary).
struct RunRecord {
    std::vector<double> t;         // [s]
    std::vector<double> load;      // [N]
    std::vector<double> load_avg;  // [N]
    double impact_time = -1.0;     // [s]
    double peak_time = -1.0;       // [s] of the peak load after impact, < 0 none
    // The analytic still-water load (sim/probes.hpp StillWaterLoad): the water alone and with
    // the bodies' whole weight [N]; NaN: no reference.
    double still_water_N = std::numeric_limits<double>::quiet_NaN();
    double still_water_with_bodies_N = std::numeric_limits<double>::quiet_NaN();
};

class FrameSink {
public:
    virtual ~FrameSink() = default;
    virtual std::string name() const = 0;
    // Called before the first frame.
    virtual void begin(const SceneInfo& info) = 0;
    // Called for every output frame, in order, from the step loop's thread. May block (back
    // pressure) but must not keep a reference to anything but the shared frame.
    virtual void consume(std::shared_ptr<const Frame> frame) = 0;
    // Called once at the end; returns false when the sink's output could not be written, with
    // a message in error().
    virtual bool finish(const RunRecord& record) = 0;
    virtual std::string error() const { return {}; }
    // What finish() left in the output folder, as paths relative to it (a folder ends in '/'),
    // for summary.json's list of outputs.
    virtual std::vector<std::string> outputs() const { return {}; }
    // True while the sink still works on frames it was given, on a thread of its own. The step
    // loop then leaves it a core (render.share_cores).
    virtual bool busy() const { return false; }
    // Milliseconds spent per stage ("render", "encode", ...) for summary.json.
    virtual std::vector<std::pair<std::string, double>> timings() const { return {}; }
};

}  // namespace surge::sim

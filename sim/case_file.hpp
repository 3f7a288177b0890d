#pragma once
// A case: validated parameters plus the geometry blocks of its case.toml (and of the case it
// extends). Everything here is checked before any output is written or any step is taken.
#include <map>
#include <string>
#include <vector>

#include "sim/dem_substep.hpp"
#include "sim/params.hpp"
#include "sim/vec.hpp"

namespace surge::sim {

struct FluidBlock {
    std::string shape;  // "rect" or "triangle"
    double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
    double depth_upstream = 0, depth_downstream = 0;  // triangle: depth at x0 and x1
    std::string where;  // "case.toml:12: [[fluid_block]] #2", for messages
    // Whether the point (flume frame) lies in the block.
    bool contains(double x, double y) const {
        if (x < x0 || x > x1 || y < y0) return false;
        if (shape == "rect") return y < y1;
        const double s = (x - x0) / (x1 - x0);
        return y < y0 + depth_upstream + s * (depth_downstream - depth_upstream);
    }
};

struct ProbeSpec {
    std::string kind;  // "front", "pressure" or "body_vx"
    std::string name;
    double x = 0, y = 0, radius = 0.01, origin = 0;
    int body = 0;  // body_vx: which body
    std::string where;
};

struct BodySpec {
    double x = 0, y = 0, angle = 0;  // [m], [m], [rad]
    double vx = 0, vy = 0;           // [m/s]
    std::string where;
};

struct Case {
    std::string name;
    std::string file;  // path of the case.toml that was loaded
    std::string dir;   // its folder
    Params params;
    std::vector<FluidBlock> fluid;
    std::vector<ProbeSpec> probes;
    std::vector<BodySpec> bodies;  // explicitly placed ([[body]]); bodies.count adds more
    std::vector<std::string> files;  // every file read (the case and what it extends)
};

using CaseError = ParamError;

// Loads `path` (a case folder or its case.toml), applies `overrides` ("key=value" from --set)
// and validates everything. Throws CaseError naming the file, the key and what was expected.
// end_time > 0: the run's --end-time, which replaces time.end in the check of the run's size.
Case load_case(const std::string& path, const std::vector<std::string>& overrides = {},
               double end_time = 0.0);

// Where a key's value came from, for a message: the file and line that set it ("case.toml:12"),
// or "--set"; the case file and "(KEY at its default)" when the key keeps its default.
std::string key_where(const Case& c, const std::string& key);

// Checks the geometry against the flume (blocks inside the walls, no overlaps, probes sane) and
// the size of the run (particles, steps) before anything is built.
void validate_case(const Case& c, double end_time = 0.0);

// Refuses a run too large to build or to finish (over 5e6 particles, over 1e8 steps) before
// any work; end_time > 0 is a run's --end-time, which replaces time.end.
void check_run_size(const Case& c, double end_time = 0.0);

// The largest step a run of these parameters can take [s]: time.dt (fixed mode), else the
// smallest of time.dt_max and the viscous limit diffusion_number l0^2 / nu; and never past
// probes.interval or output.interval, since every sample and frame time ends a step. `key`,
// when given, gets the key that sets it ("fluid.viscosity" for the viscous limit).
double largest_step(const Params& p, std::string* key = nullptr);

// Whether the scene has a gate at flume.gate_x: one that opens at flume.gate_open_time > 0, or
// one that holds the water while a deposit settles (deposit.settle) and opens at t = 0.
bool case_has_gate(const Params& p);

// The face of the end wall (the force meter), flume frame [m]: flume.length on the particle
// lattice, round(length / l0) l0, where the scene puts the wall's first layer. The fluid's
// no-penetration plane, the DEM's end wall and the renderer's meter all use it.
double end_wall_face(const Params& p);

// The largest run load_case accepts: particles (an estimate from the geometry, before building)
// and lattice points of the flume (what building the scene walks), and steps (time.end over
// the smallest of the time step bound, probes.interval and output.interval).
inline constexpr double kMaxParticles = 5e6;
inline constexpr double kMaxLatticePoints = 2e8;
inline constexpr double kMaxSteps = 1e8;
// Frame times (output.interval) and load samples (probes.interval) a run may have: a mistyped
// interval would otherwise start hours of steps, or 40 GB of pictures.
inline constexpr double kMaxFrames = 50000;
inline constexpr double kMaxSamples = 1e6;

// DEM parameters of the case (dem.*, floor.*), already checked by load_case.
DemContactParams contact_params(const Params& p);
FloorParams floor_params(const Params& p);

// render.contact_sheet_times as numbers [s] (checked by load_case, rendering or not).
std::vector<double> contact_sheet_times(const Case& c);
// render.peak_sheet_times as numbers [s]; empty when the key is empty (no peak sheet).
std::vector<double> peak_sheet_times(const Case& c);

// The body shape the case asks for (offsets from the centre [m]); throws CaseError.
std::vector<Vec> case_body_shape(const Case& c);

// A name that names an output folder (case.name, a bench study's name): it names out/<name>/,
// the staging folder beside it and the video, so a file name of at most 255 bytes with room
// for those; and no control character.
inline constexpr std::size_t kMaxNameBytes = 200;
// A tab, a newline, a NUL, ...: nothing a folder or a CSV column should be named with.
bool has_control_char(const std::string& s);

}  // namespace surge::sim

#pragma once
// Probes sampled during a run (paper Sec. 3: load on the force-meter wall).
//   load  = sum over the wall's face particles of max(p, 0) l0 width            [N]
//           (+ the bodies' DEM push on that wall, added by run_case: load.include_contact)
//   front = max x over fluid particles - origin                                   [m]
//   point pressure = mean p over fluid particles within a radius of a point       [Pa]
// The load is smoothed with a centred moving average of an odd number of samples (paper: 11).
#include <limits>
#include <string>
#include <vector>

#include "sim/case_file.hpp"
#include "sim/scene.hpp"

namespace surge::sim {

struct LoadProbe {
    std::vector<std::uint32_t> face;  // particle ids of the wall's face layer
    double l0 = 0, width = 0;
    double sample(const Particles& p) const;
};

// What one load sample is (load.sampling). 'mean': the time average of the load over the steps
// since the previous sample, as a meter that integrates over its sampling interval records it;
// 'instant': the load at the sample time alone. The MPS pressure oscillates from step to step,
// and with 'instant' a one-step spike caught by a sample counts as if it lasted the interval.
struct LoadSampler {
    bool mean = true;
    double integral = 0, span = 0;  // since the previous sample [N s], [s]
    void add(double load, double dt) {
        integral += load * dt;
        span += dt;
    }
    // The sample; `instant` is the load now (used at t = 0, when no step has been taken).
    double take(double instant) {
        const double l = mean && span > 0 ? integral / span : instant;
        integral = span = 0;
        return l;
    }
};

struct PointProbe {
    ProbeSpec spec;
    double sample(const Particles& p) const;
};

// Centred moving average; near the ends the window shrinks symmetrically.
std::vector<double> moving_average(const std::vector<double>& v, int window);
// Its value at sample i: the mean of v[i-k .. i+k], k = min(window / 2, i, size - 1 - i). It is
// final once v holds window / 2 samples after i, so a run can judge sample i that late.
double centred_average(const std::vector<double>& v, std::size_t i, int window);

struct LoadFigures {
    double impact_time = -1;  // [s], < 0: no impact
    double peak_load = 0;     // [N]
    double peak_time = -1;               // [s] of the peak, < 0: no impact
    double peak_time_after_impact = -1;  // [s]
    double final_load = 0;    // [N], mean of the averaged load over the last 10 % of the run
    double rise_time = -1;    // [s], first crossing of 10 % -> of 90 % of the peak
};
// Numbers for the paper's qualitative words ("surge forms", "bodies spread out"), taken at the
// moment of impact: the share of bodies whose centre lies within `window` of the foremost
// fluid or rigid particle, and the flow depth there (flow_depth over that window).
struct SurgeMeasures {
    double front_x = 0;           // [m]
    double front_body_share = 0;  // [-]
    double front_depth = 0;       // [m]
    // Share of all bodies with a member on the bed (within the floor contact's reach, its
    // centre less than bed_reach above the bed's face): the bodies that bed friction can hold.
    double bodies_on_bed_share = 0;  // [-]
};
// bed_reach [m]: the floor contact's reach, half the members' DEM diameter
// (dem.contact_diameter l0 / 2).
SurgeMeasures surge_measures(const Scene& s, double l0, double window, double bed_reach);

// Depth of the flow over x0 < x <= x1, normal to the bed (y = 0 is the bed's face): the
// window is cut into columns 2 l0 wide; a column's flow is the stack of fluid and rigid
// particles from one on the bed (centre within 1.5 l0 of it) upwards through gaps of at most
// 1.5 l0, so that drops and spray above it, and particles in flight, do not count. The
// deepest column's top + l0/2; 0 when no column has a particle on the bed.
double flow_depth(const Scene& s, double x0, double x1, double l0);

LoadFigures load_figures(const std::vector<double>& t, const std::vector<double>& avg,
                         double impact_threshold);

// The load on the end wall once everything has come to rest against it: an analytic reference
// for the final load (summary.json load.still_water_N and still_water_with_bodies_N). On a bed
// sloping down to the wall at theta, water of area A (per unit channel width) pools as a
// triangle of depth h at the wall, h^2 = 2 A tan(theta), when its length h / tan(theta) fits
// between the walls' faces (L); else as a trapezoid, h = A / L + L tan(theta) / 2 (theta = 0:
// the level pool A / L of a tank). Along the wall, normal to the bed, p = rho g cos(theta)
// (h - y), so F = rho g cos(theta) h^2 / 2 x load.width; for the triangle that is
// rho g sin(theta) A x load.width, the water's weight along the bed, which the wall alone holds.
//   fluid:       the case's fluid particles, A = n l0^2;
//   with_bodies: plus the bodies as water of the same weight, their whole weight along the bed
//                on the wall (none held by the bed's friction). The bodies lift the load from
//                `fluid` (all held upstream) by at least their volume's worth of water once
//                they lie in the pool, and by at most this; equal to `fluid` without bodies.
// NaN (no reference) unless the load wall is the end wall and the water pools against it: a bed
// sloping down to it, or level with an upstream wall.
struct StillWaterLoad {
    double fluid = std::numeric_limits<double>::quiet_NaN();        // [N]
    double with_bodies = std::numeric_limits<double>::quiet_NaN();  // [N]
};
StillWaterLoad still_water_load(const Params& P, const Scene& s);

}  // namespace surge::sim

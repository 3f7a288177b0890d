#pragma once
// The MPS time step (paper Sec. 2, flowchart Fig. 3). Solver::step is the algorithm, one line
// per stage. The MPS terms are Solver's own members, in solver.cpp: viscosity and gravity
// (explicit_part), Koshizuka's collision model, PND and free surface (number_density), the
// PPE source, the pressure gradient, the walls' no-penetration and the 10 G cap. The weight and
// the lattice constants are in mps_kernel, the pressure solve in pressure_poisson / ppe_twolevel,
// the rigid bodies in rigid_body, the DEM in dem_substep (sub-steps), dem_contact (body-body,
// f_col) and floor_friction (bodies against the bed and end walls, f_fric).
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sim/dem_substep.hpp"
#include "sim/mps_kernel.hpp"
#include "sim/neighbor_grid.hpp"
#include "sim/params.hpp"
#include "sim/pressure_poisson.hpp"
#include "sim/scene.hpp"
#include "sim/stage_timer.hpp"
#include "sim/thread_split.hpp"

namespace surge::sim {

// Every field is set by SolverConfig::from from the parameter table (sim/params.cpp holds the
// defaults); the initialisers below only keep a hand-made config defined.
struct SolverConfig {
    double l0 = 0.007, density = 1000, viscosity = 1e-6, gravity = 9.81, slope_rad = 0;
    double thickness = 0.1;
    double re_pnd = 0, re_lap = 0, re_grad = 0;  // [m]
    double beta = 0.95;
    bool surface_distribution = false;
    double surface_asymmetry = 0.2;
    bool mixed_source = true;
    double relaxation = 1.0, mixed_gamma = 0.1, compressibility = 0.0;
    // The mixed source's PND term is held to the stiffness of this sound speed [m/s]:
    // gamma_eff = min(gamma, (c dt / l0)^2); 0: gamma at every dt (mps.mixed_max_speed).
    double mixed_max_speed = 20.0;
    double collision_distance = 0.5, collision_restitution = 0.2;  // [l0], [-]
    double skin = 0.5;                                             // [l0]
    // Fluid centres stay within the wall faces: y >= 0 (bed), x_lo <= x <= x_hi (end walls;
    // +-infinity where the flume has none).
    bool wall_no_penetration = true;
    bool wall_free_slip = false;  // viscosity ignores wall/dummy neighbours
    bool bed_free_slip = false;   // ... those of the bed only (mps.wall_slip = free_slip_bed)
    bool ppe_particle_density = false;  // mps.ppe_density = particle
    double x_lo = -1e300, x_hi = 1e300;
    PpeSettings ppe;
    bool adaptive_dt = true;
    double dt_fixed = 1e-4, dt_max = 1e-3, courant = 0.2, diffusion_number = 0.2;
    double max_step_displacement = 1.0;  // [l0]
    bool check_energy = true;
    double max_body_overlap = 0.95;  // [contact diameter], 0 = off
    int ppe_fail_steps = 5;  // consecutive non-converged PPE solves that stop the run, 0 = never
    double accel_cap = 10.0;  // [g], 0 = off
    bool accel_cap_fluid = false;  // the cap also limits fluid particles
    DemContactParams contact;
    FloorParams floor;
    DemOptions dem;  // body_body / body_floor false: that model is not constructed
    int threads = 1;

    static SolverConfig from(const Params& p, int threads);
    Vec gravity_vector() const;  // flume frame: g (sin th, -cos th)
};

struct SolverStats {
    std::int64_t steps = 0;
    std::int64_t ppe_iterations = 0;  // total
    int ppe_iterations_max = 0;
    int ppe_not_converged = 0;
    std::int64_t pnd_term_lowered = 0;  // steps whose mixed-source PND weight was held down
    double pnd_weight_min = 0;          // the least weight used in such a step (else gamma)
    std::int64_t neighbour_rebuilds = 0;
    std::int64_t collisions = 0;  // pairs corrected by the collision model
    std::int64_t wall_penetrations = 0;  // fluid particle-steps put back on a wall face
    std::int64_t body_wall_penetrations = 0;  // body-steps put back inside the wall faces
    double dt_min = 1e300, dt_max = 0, dt_last = 0;
    int active_last = 0, unknowns_last = 0, surface_last = 0;
    long nonzeros_last = 0;            // PPE matrix
    int coarse_last = 0;               // two-level coarse unknowns (0: Jacobi, or it fell back)
    std::int64_t coarse_analyses = 0;  // steps whose coarse pattern changed (analysed anew)
    std::int64_t coarse_factorisations = 0;  // steps whose coarse matrix was formed anew
    double max_speed = 0;       // the fastest mobile particle after the last step [m/s]
    double max_speed_run = 0;   // ... after any step of the run [m/s], and when
    double max_speed_time = 0;  // [s]
    double residual_last = 0;
    std::int64_t capped = 0;  // particle-steps whose acceleration the cap limited
    int capped_last = 0;
    double step_seconds_last = 0;  // wall time of the last step (parallel.adapt_threads)
    double step_seconds = 0;       // wall time of all steps, the untimed parts between stages too
};

// Thrown when the run goes unstable: the message says what, where and what to try. quantity()
// names what failed in one word ("non_finite", "displacement", "left_domain", "open_end", "energy",
// "body_overlap", "ppe_not_converged"; the run loop's "time_step", sim/run.cpp), for summary.json;
// step() and time() say when.
class InstabilityError : public std::runtime_error {
public:
    InstabilityError(const std::string& message, std::string quantity, std::int64_t step,
                     double time)
        : std::runtime_error(message), quantity_(std::move(quantity)), step_(step), time_(time) {}
    const std::string& quantity() const { return quantity_; }
    std::int64_t step() const { return step_; }
    double time() const { return time_; }

private:
    std::string quantity_;
    std::int64_t step_;
    double time_;
};

// The whole state a run needs to go on from one moment as if it had never stopped: the scene's
// particles, walls (gates) and bodies, the solver's time, statistics and stability counters, and
// the DEM contact history (shear springs, sub-stepper state). Neighbour lists and PPE work
// arrays are not kept: they are rebuilt from the positions (see Solver::snapshot).
struct SolverSnapshot {
    Particles particles;
    std::vector<Wall> walls;
    RigidBodies bodies;
    double time = 0;
    SolverStats stats;
    std::optional<DemSubstepper> dem;
    int ppe_fail_streak = 0, ppe_fail_seen = 0;
};

class Solver {
public:
    Solver(Scene& scene, SolverConfig cfg);
    // Not copied: its PPE points into its own members (the density scale).
    Solver(const Solver&) = delete;
    Solver& operator=(const Solver&) = delete;

    // Advances one step of at most dt_limit (the run loop passes the time to the next sample).
    void step(double dt_limit);

    double time() const { return time_; }
    const SolverStats& stats() const { return stats_; }
    const StageTimer& timer() const { return timer_; }
    // Time step the next call would take without a limit.
    double next_dt() const;
    bool uses_viscosity() const { return cfg_.viscosity > 0; }
    bool has_bodies() const { return scene_.bodies.count() > 0; }
    const DemSubstepper* dem() const { return dem_ ? &*dem_ : nullptr; }
    // Kinetic energy per body [J] (deposit settling).
    double body_kinetic_energy() const;
    // Walls (gates) are opened by time only while this is true (settling keeps the gate shut).
    void set_gates_enabled(bool on) { gates_enabled_ = on; }

    // Checkpoints (the run loop's, sim/run.cpp: kept at every output frame, written on an
    // instability, restored with stability.on_instability = "reduce_dt"). snapshot() copies the
    // state and makes the next step rebuild its neighbour list, so that a run restored from the
    // snapshot (which must rebuild it) takes exactly the same steps as the run that took it.
    SolverSnapshot snapshot();
    // Puts the state of a snapshot of this solver's scene back (throws std::invalid_argument
    // when the particle or body count differs). The time-step scale is kept.
    void restore(const SolverSnapshot& s);
    // Multiplies every time step from now on by `factor` (0 < factor; cumulative): fixed dt,
    // and the adaptive dt after its Courant, diffusion and dt_max limits; and caps the steps
    // at `factor` times the longest one taken so far (a step cut to land on a sample time).
    void scale_dt(double factor);
    // Threads of the parallel loops from the next step on (at least 1). The particles come out
    // the same bit for bit with any count, so the step loop may change it between steps.
    void set_threads(int threads) { cfg_.threads = threads < 1 ? 1 : threads; }
    double dt_scale() const { return dt_scale_; }

private:
    double activation_radius() const;
    void update_walls();
    void neighbours();
    void explicit_part(double dt);
    void collision_model(double dt);
    void number_density();
    void pressure_poisson(double dt);
    void pressure_gradient(double dt);
    void wall_no_penetration();
    void body_no_penetration();
    void acceleration_cap(double dt);
    void check_stability(double dt);
    [[noreturn]] void fail_body_overlap(double dt) const;  // the "body_overlap" diagnostic

    Scene& scene_;
    SolverConfig cfg_;
    LatticeConstants k_pnd_, k_lap_, k_grad_;
    Vec g_;
    double time_ = 0.0;

    NeighborList nl_;
    PairList pairs_;  // pairs within max(re_pnd, re_lap) at x*, built in number_density()
    std::vector<std::uint32_t> owners_;  // active particles with a neighbour list: not dummies
    // The rows each thread handles in every stage (thread_split.hpp): owners_ = the mobile
    // particles, then the active walls, each part in equal shares; mobile_split_ is its first
    // part alone (mobile_ = owners_' first part), row_split_ the same cut in rows_.
    ThreadSplit split_, mobile_split_, row_split_;
    void cut_owners();
    // w(r, re) of pair q: the stored weight when re is the pair list's radius.
    double pair_weight(std::uint32_t q, double re) const {
        return re == pairs_.radius() ? pairs_.w(q) : weight(pairs_.d(q), re);
    }
    std::vector<std::uint32_t> active_;  // particles in the grid this step
    std::vector<std::uint32_t> mobile_;  // fluid + rigid
    std::vector<Vec> x_at_build_;        // mobile positions at the last list build
    bool rebuild_ = true;
    CellGrid mobile_grid_;  // mobile particles at the last rebuild, to find the active walls
    std::vector<std::uint32_t> static_ids_;
    std::vector<char> near_;  // neighbours(): static particle k within reach of a mobile one

    std::vector<double> rho_;   // particle density [kg/m^3]
    std::vector<double> ppe_scale_;  // fluid.density / rho_ (mps.ppe_density = particle)
    std::vector<Vec> v_start_;  // velocity at step start (acceleration cap, displacement)
    std::vector<Vec> x_start_;
    std::vector<Vec> x_initial_;  // for the work done by gravity
    std::vector<std::int32_t> role_;  // PPE role per particle
    std::vector<std::uint32_t> rows_;
    Eigen::VectorXd rhs_;
    std::vector<Vec> scratch_;
    PressurePoisson ppe_;
    std::optional<DemSubstepper> dem_;  // only when there are bodies and a contact model
    bool gates_enabled_ = true;

    double energy0_ = 0, mass_total_ = 0;
    SolverStats stats_;
    StageTimer timer_;

    // "" or what to change in the DEM when its fixed sub-step is too long for the stiffest
    // contact (part of an instability's remedy).
    std::string dem_remedy(double dt) const;
    // What to make smaller when the step was too long: whichever of time.courant,
    // time.diffusion_number, time.dt_max (or time.dt in fixed mode) sets it.
    std::string step_remedy() const;
    double dt_scale_ = 1.0;    // scale_dt(): reduced after an instability
    // The longest step taken (kept through restore()) and, after scale_dt(), the cap it sets:
    // a step cut to land on a sample time would otherwise not shrink with the scale.
    double dt_taken_max_ = 0.0;
    double dt_cap_ = 0.0;      // 0: none
    int ppe_fail_streak_ = 0;  // consecutive steps whose PPE did not converge
    int ppe_fail_seen_ = 0;    // stats_.ppe_not_converged at the previous check
};

}  // namespace surge::sim

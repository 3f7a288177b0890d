#include "sim/solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "sim/case_file.hpp"

namespace surge::sim {

SolverConfig SolverConfig::from(const Params& p, int threads) {
    SolverConfig c;
    c.l0 = p.real("particles.l0");
    c.density = p.real("fluid.density");
    c.viscosity = p.real("fluid.viscosity");
    c.gravity = p.real("physics.gravity");
    c.slope_rad = p.real("physics.slope_deg") * M_PI / 180.0;
    c.thickness = p.real("physics.thickness");
    c.re_pnd = p.real("mps.re_pnd") * c.l0;
    c.re_lap = p.real("mps.re_lap") * c.l0;
    c.re_grad = p.real("mps.re_grad") * c.l0;
    c.beta = p.real("mps.beta");
    c.surface_distribution = p.str("mps.surface_check") == "distribution";
    c.surface_asymmetry = p.real("mps.surface_asymmetry");
    c.mixed_source = p.str("mps.source") == "mixed";
    c.relaxation = p.real("mps.relaxation");
    c.mixed_gamma = p.real("mps.mixed_gamma");
    c.mixed_max_speed = p.real("mps.mixed_max_speed");
    c.compressibility = p.real("mps.compressibility");
    c.collision_distance = p.real("mps.collision_distance");
    c.collision_restitution = p.real("mps.collision_restitution");
    c.skin = p.real("mps.neighbor_skin");
    c.wall_no_penetration = p.flag("mps.wall_no_penetration");
    c.wall_free_slip = p.str("mps.wall_slip") == "free_slip";
    c.bed_free_slip = p.str("mps.wall_slip") == "free_slip_bed";
    c.ppe_particle_density = p.str("mps.ppe_density") == "particle";
    if (p.flag("flume.upstream_wall")) c.x_lo = 0.0;
    if (p.flag("flume.end_wall")) c.x_hi = end_wall_face(p);
    c.ppe.preconditioner = p.str("ppe.preconditioner");
    c.ppe.coarse_cell = p.real("ppe.coarse_cell") * c.l0;
    c.ppe.coarse_refresh = static_cast<int>(p.integer("ppe.coarse_refresh"));
    c.ppe.tolerance = p.real("ppe.tolerance");
    c.ppe.max_iterations = static_cast<int>(p.integer("ppe.max_iterations"));
    c.ppe.warm_start = p.flag("ppe.warm_start");
    c.adaptive_dt = p.str("time.dt_mode") == "adaptive";
    c.dt_fixed = p.real("time.dt");
    c.dt_max = p.real("time.dt_max");
    c.courant = p.real("time.courant");
    c.diffusion_number = p.real("time.diffusion_number");
    c.max_step_displacement = p.real("stability.max_step_displacement");
    c.check_energy = p.flag("stability.check_energy");
    c.max_body_overlap = p.real("stability.max_body_overlap");
    c.ppe_fail_steps = static_cast<int>(p.integer("stability.ppe_not_converged_steps"));
    c.accel_cap = p.real("mps.accel_cap");
    c.accel_cap_fluid = p.str("mps.accel_cap_applies") == "all";
    c.contact = contact_params(p);
    c.floor = floor_params(p);
    c.dem.body_body = p.flag("dem.body_body");
    c.dem.body_floor = p.flag("dem.body_floor");
    c.dem.torque = p.flag("dem.torque");
    c.dem.mode = p.str("dem.substep_mode");
    c.dem.fixed_substeps = static_cast<int>(p.integer("dem.fixed_substeps"));
    c.dem.critical_fraction = p.real("dem.critical_fraction");
    c.dem.contact_diameter = p.real("dem.contact_diameter") * p.real("particles.l0");
    c.dem.max_accel = p.real("dem.accel_cap") * p.real("physics.gravity");
    c.dem.mps_moved_bodies = true;  // bodies were moved by the MPS step before the DEM
    if (!c.dem.body_floor && !c.floor.end_walls.empty()) {
        // f_fric off, but bodies still meet the (frictionless) end walls.
        c.floor.bed = false;
        c.dem.body_floor = true;
    }
    c.threads = std::max(1, threads);
    return c;
}

Vec SolverConfig::gravity_vector() const {
    static_assert(kDim == 2, "gravity_vector: 2D flume frame");
    return Vec(gravity * std::sin(slope_rad), -gravity * std::cos(slope_rad));
}

Solver::Solver(Scene& scene, SolverConfig cfg)
    : scene_(scene), cfg_(std::move(cfg)), ppe_(cfg_.ppe) {
    k_pnd_ = lattice_constants(cfg_.l0, cfg_.re_pnd);
    k_lap_ = lattice_constants(cfg_.l0, cfg_.re_lap);
    k_grad_ = lattice_constants(cfg_.l0, cfg_.re_grad);
    g_ = cfg_.gravity_vector();
    const Particles& P = scene_.particles;
    const std::size_t n = P.size();
    rho_.assign(n, cfg_.density);
    role_.assign(n, kPpeOutside);
    for (std::uint32_t i = 0; i < n; ++i) {
        if (P.kind[i] == Kind::Rigid) rho_[i] = scene_.bodies.density[P.body[i]];
        if (is_mobile(P.kind[i]))
            mobile_.push_back(i);
        else
            static_ids_.push_back(i);
    }
    // mps.ppe_density = particle: the PPE weighs each pair by its particles' rho_water / rho,
    // as the correction divides by rho_i (pressure_gradient). Without bodies every weight is 1.
    if (cfg_.ppe_particle_density && scene_.bodies.count() > 0) {
        ppe_scale_.resize(n);
        for (std::size_t i = 0; i < n; ++i) ppe_scale_[i] = cfg_.density / rho_[i];
        ppe_.set_density_scale(&ppe_scale_);
    }
    const double m = cfg_.l0 * cfg_.l0 * cfg_.thickness;
    for (auto i : mobile_) {
        mass_total_ += rho_[i] * m;
        energy0_ += rho_[i] * m * 0.5 * P.v[i].squaredNorm();
        // The first step's Courant limit sees the initial velocities (bodies thrown at 10 m/s).
        stats_.max_speed = std::max(stats_.max_speed, P.v[i].norm());
    }
    stats_.max_speed_run = stats_.max_speed;  // the initial velocities count (at t = 0)
    stats_.max_speed_time = time_;
    x_start_ = P.x;
    v_start_ = P.v;
    x_initial_ = P.x;
    cut_owners();
    if (has_bodies() && (cfg_.dem.body_body || cfg_.dem.body_floor))
        dem_.emplace(cfg_.contact, cfg_.floor, cfg_.dem, cfg_.l0);
}

double Solver::body_kinetic_energy() const {
    const RigidBodies& b = scene_.bodies;
    if (b.count() == 0) return 0;
    double e = 0;
    for (std::size_t k = 0; k < b.count(); ++k)
        e += 0.5 * b.mass[k] * b.vc[k].squaredNorm() + 0.5 * b.inertia[k] * b.omega[k] * b.omega[k];
    return e / b.count();
}

double Solver::next_dt() const {
    if (!cfg_.adaptive_dt)
        return dt_cap_ > 0 ? std::min(cfg_.dt_fixed * dt_scale_, dt_cap_)
                           : cfg_.dt_fixed * dt_scale_;
    double dt = cfg_.dt_max;
    // Set by the last step's check_stability (before the first, from the initial velocities).
    const double umax = stats_.max_speed;
    if (umax > 0) dt = std::min(dt, cfg_.courant * cfg_.l0 / umax);
    // A particle at rest that gravity accelerates for dt moves g dt^2: the Courant number of
    // the speed it gains, g dt^2 / l0, bounds dt too (a still tank with dt_max = 1 s took a
    // first step of 1 s; at the defaults, 10 ms against dt_max's 1 ms, it changes nothing).
    if (cfg_.gravity > 0) dt = std::min(dt, std::sqrt(cfg_.courant * cfg_.l0 / cfg_.gravity));
    if (cfg_.viscosity > 0)
        dt = std::min(dt, cfg_.diffusion_number * cfg_.l0 * cfg_.l0 / cfg_.viscosity);
    dt *= dt_scale_;
    return dt_cap_ > 0 ? std::min(dt, dt_cap_) : dt;
}

// ----------------------------------------------------------------------------------------------
// One step, as in the paper's flowchart (Fig. 3).
void Solver::step(double dt_limit) {
    // Land on dt_limit (the next sample time) in equal steps instead of ending with a sliver:
    // a tiny dt makes the PND source rho/dt^2 (n - n0)/n0 stiff and the pressure spike.
    const auto wall_start = std::chrono::steady_clock::now();
    const double dt_want = next_dt();
    const double dt = dt_limit <= dt_want ? dt_limit
                                          : dt_limit / std::ceil(dt_limit / dt_want - 1e-9);
    dt_taken_max_ = std::max(dt_taken_max_, dt);
    if (split_.team != cfg_.threads) cut_owners();  // set_threads() changed the team
    {
        Particles& P = scene_.particles;
        for_owned(mobile_split_, [&](std::ptrdiff_t k) {
            const std::uint32_t i = mobile_[k];
            x_start_[i] = P.x[i];
            v_start_[i] = P.v[i];
        });
    }

    update_walls();                                                // 0. gates that open now
    { auto t = timer_.scope(Stage::Neighbours); neighbours(); }   // 1. neighbour search
    { auto t = timer_.scope(Stage::Explicit); explicit_part(dt); }  // 2. viscosity + gravity
    { auto t = timer_.scope(Stage::Collision); collision_model(dt); }  // 3. too-close pairs
    { auto t = timer_.scope(Stage::Pnd); number_density(); }      // 4. PND, free surface
    { auto t = timer_.scope(Stage::PpeAssembleSolve); pressure_poisson(dt); }  // 5. PPE
    {                                                              // 6. correction
        auto t = timer_.scope(Stage::Gradient);
        pressure_gradient(dt);
        // 7. 10 G cap (paper), before the walls' condition: the cap moves a particle to
        // x^n + dt u^{n+1}, which for a capped fluid particle (accel_cap_applies = "all") can lie
        // beyond a wall face again.
        if (cfg_.accel_cap > 0 && (has_bodies() || cfg_.accel_cap_fluid)) acceleration_cap(dt);
        wall_no_penetration();  // fluid centres back inside the wall faces
    }
    if (has_bodies()) {
        { auto t = timer_.scope(Stage::Rigid); restore_rigid_bodies(scene_.particles, scene_.bodies, dt); }  // 8.
        if (dem_) { auto t = timer_.scope(Stage::Dem); dem_->advance(scene_.particles, scene_.bodies, dt, Vec::Zero()); }  // 9. DEM sub-steps
        body_no_penetration();  // bodies back inside the wall faces, as the fluid
    }
    check_stability(dt);                                           // 10. stop on blow-up

    time_ += dt;
    ++stats_.steps;
    stats_.dt_last = dt;
    stats_.dt_min = std::min(stats_.dt_min, dt);
    stats_.dt_max = std::max(stats_.dt_max, dt);
    stats_.step_seconds_last =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    stats_.step_seconds += stats_.step_seconds_last;
}

// ----------------------------------------------------------------------------------------------
void Solver::update_walls() {
    if (!gates_enabled_) return;
    for (auto& w : scene_.walls)
        if (!w.open && w.open_time >= 0 && time_ >= w.open_time) {
            w.open = true;
            rebuild_ = true;
        }
}

// owners_ is the mobile particles (mobile_, in its order), then the active walls: each thread
// takes an equal share of both (thread_split.hpp), weighed by the length of each one's last
// neighbour list (a row's cost in every stage follows it), plus a few for the row itself.
// Before the first list build, owners_ is empty and only the mobile part is cut.
void Solver::cut_owners() {
    const auto m = static_cast<std::ptrdiff_t>(mobile_.size());
    const bool listed = owners_.size() >= mobile_.size();
    const auto w = listed ? static_cast<std::ptrdiff_t>(owners_.size()) - m : 0;
    const std::vector<std::uint32_t>& ids = listed ? owners_ : mobile_;
    split_ = ThreadSplit::parts({m, w}, cfg_.threads,
                                [&](std::ptrdiff_t k) { return 4.0 + nl_.size(ids[k]); });
    mobile_split_.team = split_.team;
    mobile_split_.cut.assign(split_.cut.begin(), split_.cut.begin() + split_.team + 1);
}

// A wall particle is in the PPE when a mobile particle is within re_lap of it, and its PND needs
// every wall/dummy particle within re_pnd of it: so walls and dummies within re_lap + re_pnd
// (+ the skin) of a mobile particle are active.
double Solver::activation_radius() const {
    return cfg_.re_lap + cfg_.re_pnd + cfg_.skin * cfg_.l0;
}

// Rebuilds the list only when a particle has moved half the skin since the last build. The
// grid holds the mobile particles plus the wall/dummy particles within reach of them; the rest
// of the walls take part in nothing this step.
void Solver::neighbours() {
    Particles& P = scene_.particles;
    if (!rebuild_ && !x_at_build_.empty()) {
        double max2 = 0;
        for (std::size_t k = 0; k < mobile_.size(); ++k)
            max2 = std::max(max2, (P.x[mobile_[k]] - x_at_build_[k]).squaredNorm());
        if (2.0 * std::sqrt(max2) <= cfg_.skin * cfg_.l0) return;
    }
    rebuild_ = false;
    ++stats_.neighbour_rebuilds;
    const double radius = std::max(cfg_.re_pnd, cfg_.re_lap) + cfg_.skin * cfg_.l0;
    const double reach = activation_radius(), r2 = reach * reach;
    active_ = mobile_;
    // A wall or dummy particle is active when some mobile particle is within reach: searched
    // from the static side in a grid of the mobile particles, stopping at the first one found;
    // static particles far from all of them fall outside that grid and cost one test. Collected
    // in index order (static_ids_ is ascending), so the result is deterministic.
    mobile_grid_.build(P.x, mobile_, 0.5 * reach);
    const auto ns = static_cast<std::ptrdiff_t>(static_ids_.size());
    near_.assign(static_ids_.size(), 0);
#pragma omp parallel for schedule(dynamic, 256) num_threads(cfg_.threads)
    for (std::ptrdiff_t k = 0; k < ns; ++k) {
        const std::uint32_t j = static_ids_[k];
        if (scene_.walls[P.wall[j]].open) continue;
        const Vec xj = P.x[j];
        near_[k] = mobile_grid_.any_candidate(
            xj, reach, [&](std::uint32_t i) { return (P.x[i] - xj).squaredNorm() < r2; });
    }
    // The inactive ones keep no pressure (the wall load sums it): those that dropped out now,
    // and after a restore() those whose snapshot pressure no step will overwrite.
    for (std::ptrdiff_t k = 0; k < ns; ++k)
        if (near_[k])
            active_.push_back(static_ids_[k]);
        else
            P.p[static_ids_[k]] = 0.0;
    // Dummies only serve as neighbours (the PND of the walls): they are in the grid but own no
    // list, so neither the list nor the per-step pair list spends time on them.
    owners_.clear();
    for (auto i : active_)
        if (P.kind[i] != Kind::Dummy) owners_.push_back(i);
    cut_owners();
    nl_.build(P.x, active_, owners_, radius, split_);
    x_at_build_.resize(mobile_.size());
    for (std::size_t k = 0; k < mobile_.size(); ++k) x_at_build_[k] = P.x[mobile_[k]];
    for (auto& r : role_) r = kPpeOutside;
    stats_.active_last = static_cast<int>(active_.size());
}

// u* = u + dt (nu lap u + g), x* = x + dt u*   (paper eq. 3). Walls have u = 0 (no slip), or
// are left out of the Laplacian (mps.wall_slip = free_slip; free_slip_bed: the bed's particles,
// its corners with the end walls included, while the end walls and the gate keep no slip).
void Solver::explicit_part(double dt) {
    Particles& P = scene_.particles;
    scratch_.resize(P.size());
    const bool visc = cfg_.viscosity > 0;  // nu = 0: no viscosity pass at all
    const double coef = 2.0 * kDim / (k_lap_.lambda * k_lap_.n0) * cfg_.viscosity;
    const double re = cfg_.re_lap;
    const bool free_slip = cfg_.wall_free_slip, bed_free_slip = cfg_.bed_free_slip;
    const std::int32_t bed = scene_.wall_index("bed");
#pragma omp parallel num_threads(mobile_split_.team) if (mobile_split_.team > 1)
    {
        const int t = thread_id(), nt = team_size();
        mobile_split_.for_each(t, nt, [&](std::ptrdiff_t k) {
            const std::uint32_t i = mobile_[k];
            Vec acc = g_;
            if (visc) {
                Vec lap = Vec::Zero();
                // In passes over the row: squared distances, then the weights of all of them
                // (square roots and divisions two or four at a time, no branch: a quarter of the
                // list lies beyond re in no order a predictor could learn; those get w = 0, the
                // same sum bit for bit), then the sum. Free slip leaves the walls out: their
                // distance counts as infinite, so their weight is 0 too.
                const auto b = nl_.begin(i), e = nl_.end(i);
                thread_local std::vector<double> wbuf;
                if (wbuf.size() < e - b) wbuf.resize(e - b);
                double* const wq = wbuf.data();
                constexpr double kFar = std::numeric_limits<double>::infinity();
                for (auto q = b; q < e; ++q) {
                    const std::uint32_t j = nl_[q];
                    const bool left_out =
                        !is_mobile(P.kind[j]) && (free_slip || (bed_free_slip && P.wall[j] == bed));
                    wq[q - b] = left_out ? kFar : (P.x[j] - P.x[i]).squaredNorm();
                }
                for (std::uint32_t q = 0; q < e - b; ++q) {
                    const double r = std::sqrt(wq[q]);
                    const double w = re / r - 1.0;
                    wq[q] = (r < re) & (r > 0.0) ? w : 0.0;
                }
                for (auto q = b; q < e; ++q) lap += (P.v[nl_[q]] - P.v[i]) * wq[q - b];
                acc += coef * lap;
            }
            scratch_[i] = P.v[i] + dt * acc;
        });
        // Every u* is computed from the old velocities: the updates wait for all of them.
#pragma omp barrier
        mobile_split_.for_each(t, nt, [&](std::ptrdiff_t k) {
            const std::uint32_t i = mobile_[k];
            P.v[i] = scratch_[i];
            P.x[i] += dt * P.v[i];
        });
    }
}

// Koshizuka's collision model: pairs closer than collision_distance l0 that still approach
// exchange normal momentum with restitution e (walls count as infinite mass). Computed from the
// velocities before the correction (Jacobi), so the result does not depend on the loop order.
void Solver::collision_model(double dt) {
    Particles& P = scene_.particles;
    const double dc = cfg_.collision_distance * cfg_.l0, dc2 = dc * dc;
    if (dc <= 0) return;
    const double e1 = 1.0 + cfg_.collision_restitution;
    std::int64_t count = 0;
#pragma omp parallel num_threads(mobile_split_.team) if (mobile_split_.team > 1) reduction(+ : count)
    mobile_split_.for_each(thread_id(), team_size(), [&](std::ptrdiff_t k) {
        const std::uint32_t i = mobile_[k];
        Vec dv = Vec::Zero();
        for (auto q = nl_.begin(i); q < nl_.end(i); ++q) {
            const std::uint32_t j = nl_[q];
            const Vec r = P.x[j] - P.x[i];
            const double d2 = r.squaredNorm();
            if (d2 >= dc2 || d2 == 0.0) continue;
            const Vec nrm = r / std::sqrt(d2);
            const double vn = (P.v[i] - P.v[j]).dot(nrm);  // > 0: approaching
            if (vn <= 0) continue;
            const double share = is_mobile(P.kind[j]) ? rho_[j] / (rho_[i] + rho_[j]) : 1.0;
            dv -= e1 * share * vn * nrm;
            ++count;
        }
        scratch_[i] = dv;
    });
    if (count == 0) return;
    stats_.collisions += count;
    for_owned(mobile_split_, [&](std::ptrdiff_t k) {
        const std::uint32_t i = mobile_[k];
        P.v[i] += scratch_[i];
        P.x[i] += dt * scratch_[i];
    });
}

// n_i = sum_j w(r_ij, re_pnd) for fluid, rigid and wall particles; PND < beta n0 -> free
// surface (p = 0). Wall particles enter the PPE only when a mobile particle is within re_lap.
void Solver::number_density() {
    Particles& P = scene_.particles;
    // Pairs at x*, shared by this stage, the PPE and the gradient (all evaluated at x*).
    // The rows are filled inside the PND loop below, each just before it is summed.
    pairs_.prepare(P.size(), nl_, std::max(cfg_.re_pnd, cfg_.re_lap));
    const double re = cfg_.re_pnd, rl = cfg_.re_lap;
    const double n0 = k_pnd_.n0, thr = cfg_.beta * n0;
    int surface = 0;
    // The owners: the dummies have no row (they only serve as neighbours) and keep the role
    // kPpeOutside that every particle gets at a list build.
#pragma omp parallel num_threads(split_.team) if (split_.team > 1) reduction(+ : surface)
    split_.for_each(thread_id(), team_size(), [&](std::ptrdiff_t k) {
        const std::uint32_t i = owners_[k];
        const Kind ki = P.kind[i];
        pairs_.add_row(P.x, nl_, i);
        double nd = 0;
        Vec asym = Vec::Zero();
        bool near_mobile = is_mobile(ki);
        int lap_neighbours = 0;  // PPE couplings; none (a particle pushed among dummies) -> p = 0
        for (auto q = pairs_.begin(i); q < pairs_.end(i); ++q) {
            const std::uint32_t j = pairs_.j(q);
            const double d = pairs_.d(q);
            if (d < re) {
                const double w = pair_weight(q, re);
                nd += w;
                if (cfg_.surface_distribution) asym += (w / d) * (P.x[j] - P.x[i]);
            }
            // Without branches: the kinds around a wall particle come in no learnable order.
            const Kind kj = P.kind[j];
            const bool in_lap = d < rl;
            near_mobile |= in_lap & is_mobile(kj);
            lap_neighbours += in_lap & (kj != Kind::Dummy);
        }
        P.n[i] = nd;
        bool surf = nd < thr || lap_neighbours == 0;
        if (!surf && cfg_.surface_distribution && is_mobile(ki))
            surf = asym.norm() / n0 > cfg_.surface_asymmetry;
        if (!near_mobile) {
            role_[i] = kPpeOutside;
        } else if (surf) {
            role_[i] = kPpeDirichlet;
            ++surface;
        } else {
            role_[i] = 0;  // row number assigned below
        }
    });
    // The rows in the owners' order, each thread's rows those of its owners.
    rows_.clear();
    row_split_.team = split_.team;
    row_split_.cut.assign(1, 0);
    for (std::size_t sg = 0; sg < split_.segments(); ++sg) {
        for (auto k = split_.cut[sg]; k < split_.cut[sg + 1]; ++k) {
            const std::uint32_t i = owners_[k];
            if (role_[i] < 0) continue;
            role_[i] = static_cast<std::int32_t>(rows_.size());
            rows_.push_back(i);
        }
        row_split_.cut.push_back(static_cast<std::ptrdiff_t>(rows_.size()));
    }
    stats_.surface_last = surface;
}

// Source term: 'pnd'  b_i = relaxation rho/dt^2 (n*_i - n0)/n0          (paper eq. 4-5)
//              'mixed' b_i = -rho/dt div(u*)_i + gamma rho/dt^2 (n*_i - n0)/n0
// The mixed source's PND term stiffens as gamma / dt^2: at a small step it turns the PND's
// particle-scale noise into pressure noise (the still tank at l0 = 5 mm: its bottom pressure
// -11 % at dt = 5e-5 s, -5,100 % at 2e-5 s, with no other sign of trouble). Its weight is held
// to the stiffness of a sound speed c, gamma_eff = min(gamma, (c dt / l0)^2), so a smaller
// step leaves the term's pressure no larger (docs/stability.md, "A time step too small").
void Solver::pressure_poisson(double dt) {
    Particles& P = scene_.particles;
    const auto n = static_cast<std::ptrdiff_t>(rows_.size());
    rhs_.resize(n);
    const double n0 = k_pnd_.n0, rho = cfg_.density;
    double weight = cfg_.mixed_source ? cfg_.mixed_gamma : cfg_.relaxation;
    if (cfg_.mixed_source && cfg_.mixed_max_speed > 0) {
        const double c = cfg_.mixed_max_speed * dt / cfg_.l0;
        if (c * c < weight) {
            weight = c * c;
            if (stats_.pnd_term_lowered++ == 0 || weight < stats_.pnd_weight_min)
                stats_.pnd_weight_min = weight;
        }
    }
    const double a_pnd = weight * rho / (dt * dt);
    const double div_coef = kDim / k_lap_.n0, re = cfg_.re_lap;
    for_owned(row_split_, [&](std::ptrdiff_t k) {
        const std::uint32_t i = rows_[k];
        double b = a_pnd * (P.n[i] - n0) / n0;
        if (cfg_.mixed_source) {
            double div = 0;
            for (auto q = pairs_.begin(i); q < pairs_.end(i); ++q) {
                const double d = pairs_.d(q);
                if (d >= re) continue;
                const std::uint32_t j = pairs_.j(q);
                div += (P.v[j] - P.v[i]).dot(P.x[j] - P.x[i]) / (d * d) * pair_weight(q, re);
            }
            b -= rho / dt * div_coef * div;
        }
        rhs_[k] = b;
    });
    const double lap_coef = 2.0 * kDim / (k_lap_.lambda * k_lap_.n0);
    const double diag_extra = rho * cfg_.compressibility / (dt * dt);
    const PpeStats st = ppe_.solve(P.x, pairs_, rows_, role_, rhs_, lap_coef, cfg_.re_lap,
                                   diag_extra, P.p, row_split_);
    stats_.ppe_iterations += st.iterations;
    stats_.ppe_iterations_max = std::max(stats_.ppe_iterations_max, st.iterations);
    stats_.unknowns_last = st.unknowns;
    stats_.nonzeros_last = st.nonzeros;
    stats_.coarse_last = st.coarse_unknowns;
    stats_.coarse_analyses += st.coarse_analysed;
    stats_.coarse_factorisations += st.coarse_factorised;
    stats_.residual_last = st.residual;
    if (!st.converged) ++stats_.ppe_not_converged;
    // Free-surface particles and those outside the PPE this step (dummy, far walls) carry no
    // pressure; walls that left the active set were zeroed at the list rebuild.
    for (auto i : active_)
        if (role_[i] < 0) P.p[i] = 0.0;
}

// grad p_i = d/n0 sum_j (p_j - p^_i) r_ij/|r_ij|^2 w(r_ij, re_grad), p^_i = min over the
// neighbourhood (Koshizuka & Oka: keeps the force repulsive); negative pressures count as 0.
// u = u* - dt/rho_i grad p, x = x* - dt^2/rho_i grad p.
void Solver::pressure_gradient(double dt) {
    Particles& P = scene_.particles;
    const double coef = kDim / k_grad_.n0, re = cfg_.re_grad;
#pragma omp parallel num_threads(mobile_split_.team) if (mobile_split_.team > 1)
    {
        const int t = thread_id(), nt = team_size();
        mobile_split_.for_each(t, nt, [&](std::ptrdiff_t k) {
            const std::uint32_t i = mobile_[k];
            // sum_j (p_j - pmin) c_ij = sum_j p_j c_ij - pmin sum_j c_ij with c_ij = w
            // r_ij/|r_ij|^2: one pass gives both sums and the minimum.
            double pmin = std::max(P.p[i], 0.0);
            Vec sum_p = Vec::Zero(), sum_c = Vec::Zero();
            for (auto q = pairs_.begin(i); q < pairs_.end(i); ++q) {
                const std::uint32_t j = pairs_.j(q);
                const double d = pairs_.d(q);
                if (role_[j] == kPpeOutside || d >= re) continue;
                const double pj = std::max(P.p[j], 0.0);
                pmin = std::min(pmin, pj);
                const Vec c = (pair_weight(q, re) / (d * d)) * (P.x[j] - P.x[i]);
                sum_p += pj * c;
                sum_c += c;
            }
            const Vec grad = sum_p - pmin * sum_c;
            scratch_[i] = -(coef * dt / rho_[i]) * grad;
        });
        // The gradient reads the positions x*: the updates wait for all of them.
#pragma omp barrier
        mobile_split_.for_each(t, nt, [&](std::ptrdiff_t k) {
            const std::uint32_t i = mobile_[k];
            P.v[i] += scratch_[i];
            P.x[i] += dt * scratch_[i];
        });
    }
}

// The wall particles' lattice is bumpy at the scale l0, and a wall particle with only a thin film
// over it is a free-surface particle (p = 0) that does not push back: a film particle sinks into
// the notch between two face particles, where the collision model (0.5 l0) holds it for good.
// The walls' faces are planes of the flume frame, so a fluid centre that crossed one is put back
// on it and its velocity into the wall removed (an inelastic contact; the tangential velocity is
// kept, the viscous term already gives the wall's drag).
void Solver::wall_no_penetration() {
    if (!cfg_.wall_no_penetration) return;
    Particles& P = scene_.particles;
    std::int64_t count = 0;
#pragma omp parallel num_threads(mobile_split_.team) if (mobile_split_.team > 1) reduction(+ : count)
    mobile_split_.for_each(thread_id(), team_size(), [&](std::ptrdiff_t k) {
        const std::uint32_t i = mobile_[k];
        if (P.kind[i] != Kind::Fluid) return;
        Vec& x = P.x[i];
        Vec& v = P.v[i];
        bool hit = false;
        if (x.y() < 0.0) {
            x.y() = 0.0;
            v.y() = std::max(v.y(), 0.0);
            hit = true;
        }
        if (x.x() < cfg_.x_lo) {
            x.x() = cfg_.x_lo;
            v.x() = std::max(v.x(), 0.0);
            hit = true;
        }
        if (x.x() > cfg_.x_hi) {
            x.x() = cfg_.x_hi;
            v.x() = std::min(v.x(), 0.0);
            hit = true;
        }
        count += hit;
    });
    stats_.wall_penetrations += count;
}

// The same for the bodies, as wholes: a body with a member centre beyond a wall face is moved
// back by the deepest such overlap and loses its velocity into that wall. Without the bed in
// the DEM (f_fric off), only the wall particles' pressure holds a body up, and bodies driven
// into the corner of the bed and the meter wall by the others' contact forces were pushed
// through the bed (debris_collision, 2026-12-17: a member left the domain at 3.01 s, at any
// time step). With the bed in the DEM its spring keeps the members above y = l0 / 2, so this
// never acts there.
void Solver::body_no_penetration() {
    if (!cfg_.wall_no_penetration) return;
    Particles& P = scene_.particles;
    RigidBodies& B = scene_.bodies;
    std::int64_t count = 0;
    for (std::size_t b = 0; b < B.count(); ++b) {
        double down = 0, left = 0, right = 0;  // deepest overlap beyond each face
        for (auto k = B.member_off[b]; k < B.member_off[b + 1]; ++k) {
            const Vec& x = P.x[B.members[k]];
            down = std::max(down, -x.y());
            left = std::max(left, cfg_.x_lo - x.x());
            right = std::max(right, x.x() - cfg_.x_hi);
        }
        if (down <= 0 && left <= 0 && right <= 0) continue;
        if (down > 0) B.vc[b].y() = std::max(B.vc[b].y(), 0.0);
        if (left > 0) B.vc[b].x() = std::max(B.vc[b].x(), 0.0);
        if (right > 0) B.vc[b].x() = std::min(B.vc[b].x(), 0.0);
        B.xc[b] += Vec(left - right, down);
        ++count;
    }
    if (count == 0) return;
    set_body_particles(P, B);
    stats_.body_wall_penetrations += count;
}

// Paper Sec. 2.3: high-frequency spikes (MPS pressure oscillation, DEM) are limited by capping
// any particle's acceleration over the step at accel_cap g. Applied before the rigid-body
// restoration, which sums the member momenta; a capped particle moves to x^n + dt u^{n+1}.
void Solver::acceleration_cap(double dt) {
    Particles& P = scene_.particles;
    const double amax = cfg_.accel_cap * cfg_.gravity, dv_max = amax * dt;
    int capped = 0;
#pragma omp parallel num_threads(mobile_split_.team) if (mobile_split_.team > 1) reduction(+ : capped)
    mobile_split_.for_each(thread_id(), team_size(), [&](std::ptrdiff_t k) {
        const std::uint32_t i = mobile_[k];
        if (!cfg_.accel_cap_fluid && P.kind[i] == Kind::Fluid) return;
        const Vec dv = P.v[i] - v_start_[i];
        const double d = dv.norm();
        if (d <= dv_max) return;
        P.v[i] = v_start_[i] + dv * (dv_max / d);
        P.x[i] = x_start_[i] + dt * P.v[i];
        ++capped;
    });
    stats_.capped += capped;
    stats_.capped_last = capped;
}

// NaN/Inf, a particle moving more than max_step_displacement l0 in one step, a particle leaving
// the domain, a pressure solve that failed, kinetic energy beyond what gravity can supply.
void Solver::check_stability(double dt) {
    const Particles& P = scene_.particles;
    const SceneInfo& info = scene_.info;
    const double lim2 = std::pow(cfg_.max_step_displacement * cfg_.l0, 2);
    const double margin = 4.0 * cfg_.l0;
    const Vec lo = info.domain_min - Vec::Constant(margin);
    // Splashes thrown up come back down under gravity: only far above is "escaped".
    const Vec hi = info.domain_max + Vec::Constant(margin) +
                   Vec::UnitY() * 20.0 * (info.domain_max.y() - info.domain_min.y());
    const double m = cfg_.l0 * cfg_.l0 * cfg_.thickness;
    double ke = 0, ke_rigid = 0, work = 0, umax2 = 0;
    auto fail = [&](std::uint32_t i, const char* quantity, const std::string& what,
                    const std::string& remedy) {
        std::ostringstream os;
        os.precision(6);
        os << "unstable at step " << stats_.steps + 1 << ", t = " << time_ + dt << " s, dt = " << dt
           << " s: particle " << i << " (" << kind_name(P.kind[i]) << ") at (" << P.x[i].x() << ", "
           << P.x[i].y() << ") m, velocity (" << P.v[i].x() << ", " << P.v[i].y()
           << ") m/s, pressure " << P.p[i] << " Pa: " << what << ". Try: " << remedy;
        throw InstabilityError(os.str(), quantity, stats_.steps + 1, time_ + dt);
    };
    for (auto i : mobile_) {
        const Vec& x = P.x[i];
        if (!x.allFinite() || !P.v[i].allFinite() || !std::isfinite(P.p[i]))
            fail(i, "non_finite", "position, velocity or pressure is not finite", step_remedy());
        if ((x - x_start_[i]).squaredNorm() > lim2) {
            std::ostringstream moved;  // the velocity may be a wall's or a body's, not the move
            moved.precision(3);
            moved << "moved " << (x - x_start_[i]).norm() / cfg_.l0 << " l0 in one step, from ("
                  << std::setprecision(6) << x_start_[i].x() << ", " << x_start_[i].y()
                  << ") m with velocity (" << v_start_[i].x() << ", " << v_start_[i].y()
                  << ") m/s at the step's start (the position and velocity above are after "
                     "the walls' and the bodies' corrections), more than "
                     "stability.max_step_displacement = "
                  << std::setprecision(3) << std::sqrt(lim2) / cfg_.l0 << " l0";
            fail(i, "displacement", moved.str(), dem_remedy(dt) + step_remedy());
        }
        if ((x.array() < lo.array()).any() || (x.array() > hi.array()).any()) {
            // Through an end the scene has no wall at (flume.end_wall or upstream_wall false),
            // water that runs off is no instability, but it ends the run all the same.
            const auto no_wall = [&](const char* name) {
                const int w = scene_.wall_index(name);
                return w < 0 || scene_.wall_face[static_cast<std::size_t>(w)].empty();
            };
            const bool off_end = x.x() > hi.x() && no_wall("end");
            const bool off_start = x.x() < lo.x() && no_wall("upstream");
            if (off_end || off_start)
                fail(i, "open_end",
                     std::string("left the domain through the flume's open ") +
                         (off_end ? "end (flume.end_wall = false)"
                                  : "upstream end (flume.upstream_wall = false)"),
                     "an end wall there, or a longer flume.length, or a shorter run: water that "
                     "runs off an open end ends the run (a smaller time step does not help)");
            fail(i, "left_domain", "left the domain", "a smaller time step, or more wall layers");
        }
        umax2 = std::max(umax2, P.v[i].squaredNorm());
        const double ke_i = 0.5 * rho_[i] * m * P.v[i].squaredNorm();
        ke += ke_i;
        if (P.kind[i] == Kind::Rigid) ke_rigid += ke_i;
    }
    // The fastest mobile particle's speed, found in this pass over them: next_dt's Courant
    // limit for the next step reads it.
    stats_.max_speed = std::sqrt(umax2);
    if (stats_.max_speed > stats_.max_speed_run) {
        stats_.max_speed_run = stats_.max_speed;
        stats_.max_speed_time = time_ + dt;
    }
    if (dem_ && cfg_.max_body_overlap > 0 &&
        dem_->stats().body_overlap_last > cfg_.max_body_overlap)
        fail_body_overlap(dt);
    if (cfg_.check_energy) {
        // Work of gravity since the start bounds the kinetic energy (viscosity and collisions
        // only remove energy); allow a factor 2 and one particle-diameter drop of slack.
        for (auto i : mobile_) work += rho_[i] * m * g_.dot(P.x[i] - x_initial_[i]);
        const double slack = mass_total_ * cfg_.gravity * cfg_.l0;
        if (ke > 2.0 * (energy0_ + std::max(work, 0.0)) + slack) {
            // The remedy names what was seen: a DEM sub-step too long for the springs, bodies
            // held back by the acceleration cap (a capped body pushes the water without being
            // slowed by it: bodies dropped into water, docs/stability.md).
            std::string remedy = dem_remedy(dt);
            if (has_bodies() && cfg_.accel_cap > 0 && stats_.capped_last > 0)
                remedy += "a larger mps.accel_cap (" + std::to_string(stats_.capped_last) +
                          " rigid particles were capped this step: a capped body is not slowed "
                          "by the water it pushes), or ";
            remedy += step_remedy() + ", or a tighter ppe.tolerance";
            std::ostringstream os;
            os << "unstable at step " << stats_.steps + 1 << ", t = " << time_ + dt
               << " s: kinetic energy " << ke << " J (bodies " << ke_rigid
               << " J) exceeds twice the initial energy plus the work of gravity ("
               << energy0_ + std::max(work, 0.0)
               << " J): the run is gaining energy. Try: " << remedy;
            throw InstabilityError(os.str(), "energy", stats_.steps + 1, time_ + dt);
        }
    }
    // The PPE solve counts its failures (CG at ppe.max_iterations); one now and then is harmless,
    // a run of them means the pressure is garbage.
    ppe_fail_streak_ = stats_.ppe_not_converged > ppe_fail_seen_ ? ppe_fail_streak_ + 1 : 0;
    ppe_fail_seen_ = stats_.ppe_not_converged;
    if (cfg_.ppe_fail_steps > 0 && ppe_fail_streak_ >= cfg_.ppe_fail_steps) {
        std::ostringstream os;
        os << "unstable at step " << stats_.steps + 1 << ", t = " << time_ + dt << " s, dt = " << dt
           << " s: the pressure solve did not converge for " << ppe_fail_streak_
           << " consecutive steps (CG stopped at ppe.max_iterations = " << cfg_.ppe.max_iterations
           << " with relative residual " << stats_.residual_last << ", tolerance "
           << cfg_.ppe.tolerance << "). Try: a larger ppe.max_iterations"
           << (cfg_.ppe.preconditioner == "twolevel"
                   ? std::string(", or a looser ppe.tolerance")
                   : std::string(", or ppe.preconditioner = \"twolevel\" (the fastest to "
                                 "converge; \"") +
                         cfg_.ppe.preconditioner + "\" is set)")
           << "; a smaller time step helps only when the pressure field itself is stiff";
        throw InstabilityError(os.str(), "ppe_not_converged", stats_.steps + 1, time_ + dt);
    }
}

// Two bodies whose members came within (1 - max_body_overlap) D of each other: the DEM contact
// did not stop them. A linear spring stops a member pair closing at v within one contact
// diameter only if v < D sqrt(k_n / m_eff), m_eff the bodies' reduced mass (1.9 m/s for two of
// the paper's plus-bodies, 27.9 g each, at 1 N/mm; several member pairs in touch at once stop
// somewhat faster bodies). Past that the members pass each other and the bodies end up inside
// each other (the restitution case at 2 m/s each way: stuck; at 10 m/s: through), with exit 0
// until this check. At 0.95 D the contact's normal, d / |d|, is already set by a few tenths of a
// millimetre. What it does not see: bodies that meet off-centre and lock with their members
// between each other's (two plus-bodies at 5 m/s each way, 3.5 mm off the line: centres
// 5.9 mm apart, no member pair deeper than 0.54 D), docs/stability.md.
void Solver::fail_body_overlap(double dt) const {
    const DemStats& d = dem_->stats();
    const RigidBodies& B = scene_.bodies;
    const auto a = static_cast<std::size_t>(d.body_overlap_a),
               b = static_cast<std::size_t>(d.body_overlap_b);
    const double diameter = member_diameter(cfg_.dem, cfg_.l0);
    const double m_eff = B.mass[a] * B.mass[b] / (B.mass[a] + B.mass[b]);
    const double v_stop = diameter * std::sqrt(cfg_.contact.k_n / m_eff);
    std::ostringstream os;
    os.precision(3);
    os << "unstable at step " << stats_.steps + 1 << ", t = " << std::setprecision(6) << time_ + dt
       << " s: bodies " << a << " and " << b << " (centres (" << B.xc[a].x() << ", " << B.xc[a].y()
       << ") and (" << B.xc[b].x() << ", " << B.xc[b].y()
       << ") m) pass into each other: two of their member particles overlap by "
       << std::setprecision(3) << d.body_overlap_last
       << " of the contact diameter D = " << diameter * 1e3
       << " mm, more than stability.max_body_overlap = " << cfg_.max_body_overlap
       << ". They move at " << (B.vc[a] - B.vc[b]).norm()
       << " m/s relative to each other now; a member pair of these bodies stops within D only "
          "when closing below about "
       << v_stop << " m/s (D sqrt(dem.k_n / m_eff), dem.k_n = " << cfg_.contact.k_n
       << " N/m, m_eff = " << m_eff * 1e3 << " g). Try: stiffer springs (dem.k_n and dem.k_s)"
       << (cfg_.dem.max_accel > 0 ? ", a larger dem.accel_cap (it caps the contact's deceleration)"
                                  : "")
       << ", slower bodies, or stability.max_body_overlap = 0 to let them pass";
    throw InstabilityError(os.str(), "body_overlap", stats_.steps + 1, time_ + dt);
}

// What sets the time step, as a remedy: in fixed mode time.dt; else the smallest of the
// adaptive step's limits (next_dt): the Courant number's (of the fastest particle, or of the
// speed gravity gives in one step), the viscosity's diffusion number, or dt_max. A run whose
// step the viscosity sets is not helped by a smaller Courant number (fluid.viscosity = 1 with
// time.diffusion_number = 5 was told so, 2026-12-24).
std::string Solver::step_remedy() const {
    if (!cfg_.adaptive_dt) return "a smaller time.dt (time.dt in fixed mode sets every step)";
    double courant = cfg_.gravity > 0 ? std::sqrt(cfg_.courant * cfg_.l0 / cfg_.gravity)
                                      : std::numeric_limits<double>::infinity();
    if (stats_.max_speed > 0)
        courant = std::min(courant, cfg_.courant * cfg_.l0 / stats_.max_speed);
    const double diffusion = cfg_.viscosity > 0
                                 ? cfg_.diffusion_number * cfg_.l0 * cfg_.l0 / cfg_.viscosity
                                 : std::numeric_limits<double>::infinity();
    if (diffusion < courant && diffusion < cfg_.dt_max)
        return "a smaller time.diffusion_number (the viscosity's limit sets the step, " +
               std::string("not the Courant number's)");
    if (cfg_.dt_max < courant) return "a smaller time.dt_max (it sets the step) or time.courant";
    return "a smaller time.courant (or time.dt_max)";
}

// A sub-step longer than half the contact time t_c = pi sqrt(m_eff / k) of the stiffest contact
// is past the stability limit of the explicit contact integration (h < 2 / omega = 0.64 t_c
// undamped; measured with 10 plus-bodies at k = 1000 N/mm: 4 sub-steps of 1 ms stable, 3 not).
// Judged by the longest step so far: the energy builds up over the long steps, while the one
// where a check fires may be a short step cut to land on a sample time.
std::string Solver::dem_remedy(double dt) const {
    if (!dem_) return "";
    if (dem_->options().mode != "fixed") {
        // Adaptive sub-steps follow the springs up to their bound; springs too stiff for it
        // leave sub-steps too long for the contacts, which no smaller MPS step mends as well.
        if (dem_->stats().substeps_last < dem_->options().max_substeps) return "";
        std::ostringstream os;
        os << "softer dem.k_n / dem.k_s / floor.k (the adaptive DEM took its most, "
           << dem_->options().max_substeps
           << " sub-steps, in the last step, and needed more), or a larger "
              "dem.critical_fraction, or ";
        return os.str();
    }
    dt = std::max(dt, stats_.dt_max);
    DemOptions one_per_contact = dem_->options();
    one_per_contact.mode = "adaptive";
    one_per_contact.critical_fraction = 1.0;  // substeps_for() then gives ceil(dt / t_c)
    const DemSubstepper probe(cfg_.contact, cfg_.floor, one_per_contact, cfg_.l0);
    const int per_contact = probe.substeps_for(dt, scene_.bodies);
    if (dem_->options().fixed_substeps >= 2 * per_contact) return "";
    std::ostringstream os;
    os << "more DEM sub-steps (" << dem_->options().fixed_substeps
       << " per step leave less than 2 per contact time pi sqrt(m/k); dem.substep_mode = "
          "\"adaptive\", a larger dem.fixed_substeps, or softer dem.k_n / floor.k), or ";
    return os.str();
}

// ----------------------------------------------------------------------------------------------
// Checkpoints. The neighbour list is not copied: it is rebuilt after a restore, and forced to be
// rebuilt after a snapshot as well, so both runs continue from a freshly built list (the same
// pairs in the same order) and take bit-identical steps.
SolverSnapshot Solver::snapshot() {
    rebuild_ = true;
    SolverSnapshot s;
    s.particles = scene_.particles;
    s.walls = scene_.walls;
    s.bodies = scene_.bodies;
    s.time = time_;
    s.stats = stats_;
    s.dem = dem_;
    s.ppe_fail_streak = ppe_fail_streak_;
    s.ppe_fail_seen = ppe_fail_seen_;
    return s;
}

void Solver::restore(const SolverSnapshot& s) {
    if (s.particles.size() != scene_.particles.size() ||
        s.bodies.count() != scene_.bodies.count() || s.walls.size() != scene_.walls.size() ||
        s.dem.has_value() != dem_.has_value())
        throw std::invalid_argument("Solver::restore: the snapshot is of another scene");
    scene_.particles = s.particles;
    scene_.walls = s.walls;
    scene_.bodies = s.bodies;
    time_ = s.time;
    stats_ = s.stats;
    dem_ = s.dem;
    ppe_fail_streak_ = s.ppe_fail_streak;
    ppe_fail_seen_ = s.ppe_fail_seen;
    rebuild_ = true;
}

void Solver::scale_dt(double factor) {
    if (!(factor > 0) || !std::isfinite(factor))
        throw std::invalid_argument("Solver::scale_dt: factor must be positive and finite");
    dt_scale_ *= factor;
    // The steps from now on are also at most `factor` times the longest taken so far: a step
    // that was cut short to land on a sample time (a fixed 4 ms step landing on 2 ms samples)
    // would otherwise stay as it was, and the retry repeat the failure.
    dt_cap_ = (dt_cap_ > 0 ? dt_cap_ : dt_taken_max_) * factor;
}

const char* kind_name(Kind k) {
    switch (k) {
        case Kind::Fluid:
            return "fluid";
        case Kind::Wall:
            return "wall";
        case Kind::Dummy:
            return "dummy";
        case Kind::Rigid:
            return "rigid";
    }
    return "?";
}

}  // namespace surge::sim

// DEM contacts and sub-stepping (paper Sec. 2.3). Oracles are physics: restitution of a binary
// collision equals the input e, momentum is conserved, a block on an incline slides with
// g (sin th - mu cos th) or stays put when tan th < mu, a resting pile is carried by its supports.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "sim/body_shapes.hpp"
#include "sim/dem_contact.hpp"
#include "sim/dem_substep.hpp"
#include "sim/floor_friction.hpp"
#include "sim/rigid_body.hpp"

using ::testing::HasSubstr;

namespace surge::sim {
namespace {

constexpr double kL0 = 0.007;
constexpr double kPumice = 1140.0;                           // kg/m^3
constexpr double kParticleMass = kPumice * kL0 * kL0 * 0.1;  // 0.1 m channel width
constexpr double kG = 9.81;
constexpr double kDt = 5e-4;  // an MPS-like step for l0 = 7 mm

double deg(double d) { return d * std::numbers::pi / 180.0; }

// ---------------------------------------------------------------------------------------------
// Parameter checks

TEST(DemParams, DefaultsArePapersAndValid) {
    EXPECT_EQ(check_dem_params({}, {}, {}), "");
    const DemContactParams c;
    EXPECT_EQ(c.k_n, 1000.0);  // 1 N/mm
    EXPECT_EQ(c.k_s, 1000.0);
    EXPECT_EQ(c.mu, 0.5);
    EXPECT_EQ(c.restitution, 0.2);
    const FloorParams f;
    EXPECT_EQ(f.k, 1000.0);
    EXPECT_EQ(f.mu, 10.0);
}

TEST(DemParams, BadValuesAreRejectedNamingTheirKey) {
    struct Case {
        const char* key;
        DemContactParams c;
        FloorParams f;
    };
    std::vector<Case> cases;
    auto contact = [&](const char* key, auto set) {
        Case k{key, {}, {}};
        set(k.c);
        cases.push_back(k);
    };
    auto floor = [&](const char* key, auto set) {
        Case k{key, {}, {}};
        set(k.f);
        cases.push_back(k);
    };
    contact("dem.k_n", [](DemContactParams& c) { c.k_n = -1; });
    contact("dem.k_s", [](DemContactParams& c) { c.k_s = -1; });
    contact("dem.mu", [](DemContactParams& c) { c.mu = -0.1; });
    contact("dem.restitution", [](DemContactParams& c) { c.restitution = 0; });
    contact("dem.restitution", [](DemContactParams& c) { c.restitution = 1.5; });
    contact("dem.restitution", [](DemContactParams& c) { c.restitution = std::nan(""); });
    contact("dem.tangential_damping", [](DemContactParams& c) { c.tangential_damping_ratio = -1; });
    floor("floor.k", [](FloorParams& f) { f.k = -5; });
    floor("floor.mu", [](FloorParams& f) { f.mu = -1; });
    floor("floor.restitution", [](FloorParams& f) { f.restitution = -0.2; });
    floor("floor.restitution", [](FloorParams& f) { f.restitution = 1.01; });
    for (const auto& k : cases) {
        const std::string msg = check_dem_params(k.c, k.f, {});
        EXPECT_THAT(msg, HasSubstr(k.key)) << k.key << ": " << msg;
    }
    DemOptions o;
    o.mode = "sometimes";
    EXPECT_THAT(check_dem_params({}, {}, o), HasSubstr("dem.substep_mode"));
    // e = 1 (elastic) is allowed; k = 0 and mu = 0 are allowed (no spring / frictionless).
    DemContactParams edge;
    edge.restitution = 1.0;
    edge.mu = 0.0;
    edge.k_s = 0.0;
    EXPECT_EQ(check_dem_params(edge, {}, {}), "");
}

TEST(DemContact, DampingRatioGivesTheDampedOscillatorsRestitution) {
    // A linear spring-dashpot with damping ratio h rebounds with e = exp(-pi h / sqrt(1 - h^2)).
    for (double e : {0.05, 0.2, 0.5, 0.9, 1.0}) {
        const double h = damping_ratio(e);
        EXPECT_NEAR(std::exp(-std::numbers::pi * h / std::sqrt(1 - h * h)), e, 1e-12);
    }
}

// ---------------------------------------------------------------------------------------------
// Binary head-on collisions in vacuum

struct Collision {
    double e = 0;               // measured: relative normal velocity after / before
    double momentum_error = 0;  // |P_after - P_before| / |P_before|
    double omega_after = 0;     // max |omega| after the collision
    int substeps_per_step = 0;
};

// Body A (pumice) moves at +0.4 m/s towards body B (1.5 x denser) moving at -0.1 m/s along x;
// `gap` is the initial surface gap [m]. coupled = true runs the coupled solver's sequence with
// no fluid: the "MPS step" moves every member particle by x += v dt, restore_rigid_bodies()
// rebuilds the bodies, then the DEM runs with mps_moved_bodies = true.
Collision collide(const std::string& shape, double e, DemOptions opt, double gap,
                  bool coupled = false, double y_offset = 0.0, double damping_mass = 0.0) {
    const double reach = shape == "plus" ? 3 * kL0 : kL0;  // centre distance at first touch
    Particles p;
    RigidBodies b;
    b.add(p, make_shape(shape, kL0), Vec(0, 0.1), 0, kPumice, kParticleMass);
    b.add(p, make_shape(shape, kL0), Vec(reach + gap, 0.1 + y_offset), 0, 1.5 * kPumice,
          1.5 * kParticleMass);
    b.vc[0] = Vec(0.4, 0);
    b.vc[1] = Vec(-0.1, 0);
    set_body_particles(p, b);
    DemContactParams c;
    c.restitution = e;
    c.damping_mass = damping_mass;
    opt.body_floor = false;
    opt.mps_moved_bodies = coupled;
    DemSubstepper dem(c, FloorParams{}, opt, kL0);
    const Vec p0 = b.mass[0] * b.vc[0] + b.mass[1] * b.vc[1];
    const double v_before = b.vc[0][0] - b.vc[1][0];
    bool touched = false;
    Collision out;
    for (int step = 0; step < 4000; ++step) {
        if (coupled) {
            for (std::size_t i = 0; i < p.size(); ++i) p.x[i] += kDt * p.v[i];
            restore_rigid_bodies(p, b, kDt);
        }
        dem.advance(p, b, kDt, Vec::Zero());
        out.substeps_per_step = dem.stats().substeps_last;
        touched = touched || dem.stats().contacts_last > 0;
        if (touched && dem.stats().contacts_last == 0) break;
    }
    EXPECT_TRUE(touched);
    EXPECT_EQ(dem.stats().contacts_last, 0);
    out.e = (b.vc[1][0] - b.vc[0][0]) / v_before;
    out.momentum_error = (b.mass[0] * b.vc[0] + b.mass[1] * b.vc[1] - p0).norm() / p0.norm();
    out.omega_after = std::max(std::abs(b.omega[0]), std::abs(b.omega[1]));
    return out;
}

// Initial gaps spread the moment of first touch over the sub-step, so the tolerances below are
// met for every phase of the contact events, not for one lucky one.
std::vector<double> phase_gaps() {
    std::vector<double> g;
    for (int j = 0; j < 7; ++j) g.push_back(1e-3 + j * 0.5 * kDt / 7.0);
    return g;
}

TEST(DemCollision, RestitutionMatchesInputForSingleAndPlusBodies) {
    for (const std::string shape : {"single", "plus"})
        for (double e : {0.2, 0.5, 0.9})
            for (const char* mode : {"adaptive", "fixed"})
                for (double gap : phase_gaps()) {
                    DemOptions opt;
                    opt.mode = mode;
                    const Collision r = collide(shape, e, opt, gap);
                    EXPECT_NEAR(r.e, e, 0.05 * e) << shape << " e=" << e << " " << mode;
                    EXPECT_LT(r.momentum_error, 1e-10) << shape << " e=" << e << " " << mode;
                }
}

// dem.damping_mass = "particle" (the paper's text: m in c = 2 h sqrt(m k) is the particle's
// mass): the dashpot is sqrt(m_p / m_eff) as strong, so one contact of two plus bodies (5 and
// 7.5 particle masses, m_eff = 3 m_p) returns the restitution of the damping ratio
// h / sqrt(3): e' = exp(-pi h' / sqrt(1 - h'^2)), above the input e.
TEST(DemCollision, ParticleDampingMassGivesTheWeakerDashpotsRestitution) {
    for (double e : {0.2, 0.5})
        for (double gap : phase_gaps()) {
            const double h = damping_ratio(e) / std::sqrt(3.0);
            const double expected = std::exp(-M_PI * h / std::sqrt(1 - h * h));
            DemOptions opt;
            const Collision r = collide("plus", e, opt, gap, false, 0.0, kParticleMass);
            EXPECT_NEAR(r.e, expected, 0.05 * expected) << "input e = " << e;
            EXPECT_GT(r.e, 1.3 * e) << "input e = " << e;
            EXPECT_LT(r.momentum_error, 1e-10);
        }
}

TEST(DemCollision, AdaptiveAndFixed100AgreeWithin2Percent) {
    double worst = 0;
    for (const std::string shape : {"single", "plus"})
        for (double e : {0.2, 0.5, 0.9})
            for (double gap : phase_gaps()) {
                DemOptions adaptive, fixed;
                fixed.mode = "fixed";
                const Collision a = collide(shape, e, adaptive, gap);
                const Collision f = collide(shape, e, fixed, gap);
                EXPECT_EQ(f.substeps_per_step, 100);
                EXPECT_LT(a.substeps_per_step, 100);  // the point of adaptive
                worst = std::max(worst, std::abs(a.e - f.e) / f.e);
                EXPECT_NEAR(a.e, f.e, 0.02 * f.e) << shape << " e=" << e << " gap=" << gap;
            }
    std::printf("[ info ] worst |e_adaptive - e_fixed100| / e_fixed100 = %.4f\n", worst);
}

TEST(DemCollision, CoupledModeGivesTheSameRestitution) {
    // MPS drift + restoration, then DEM with mps_moved_bodies = true: the same collision.
    for (const std::string shape : {"single", "plus"})
        for (double e : {0.2, 0.5, 0.9})
            for (double gap : phase_gaps()) {
                const Collision r = collide(shape, e, DemOptions{}, gap, /*coupled=*/true);
                EXPECT_NEAR(r.e, e, 0.05 * e) << shape << " e=" << e;
                EXPECT_LT(r.momentum_error, 1e-10);
            }
}

TEST(DemCollision, OffCentreHitRotatesOnlyWithTorqueOption) {
    // Paper: contact forces do not rotate the body.
    const Collision no_torque = collide("plus", 0.5, DemOptions{}, 1e-3, false, 0.5 * kL0);
    EXPECT_EQ(no_torque.omega_after, 0.0);
    DemOptions opt;
    opt.torque = true;
    const Collision with_torque = collide("plus", 0.5, opt, 1e-3, false, 0.5 * kL0);
    EXPECT_GT(with_torque.omega_after, 0.1);
    EXPECT_LT(with_torque.momentum_error, 1e-10);
}

TEST(DemCollision, TorqueOptionConservesAngularMomentum) {
    Particles p;
    RigidBodies b;
    b.add(p, make_shape("plus", kL0), Vec(0, 0.1), 0.3, kPumice, kParticleMass);
    b.add(p, make_shape("line3", kL0), Vec(0.03, 0.1 + 0.5 * kL0), -0.2, 2 * kPumice,
          2 * kParticleMass);
    b.vc[0] = Vec(0.5, 0.05);
    b.omega[0] = 3;
    b.vc[1] = Vec(-0.2, 0);
    set_body_particles(p, b);
    auto angular = [&] {
        double l = 0;
        for (std::size_t k = 0; k < 2; ++k)
            l += b.mass[k] * cross(b.xc[k], b.vc[k]) + b.inertia[k] * b.omega[k];
        return l;
    };
    DemOptions opt;
    opt.torque = true;
    opt.body_floor = false;
    DemContactParams c;
    c.mu = 0.3;
    DemSubstepper dem(c, FloorParams{}, opt, kL0);
    const double l0 = angular();
    const double scale = b.mass[0] * 0.1 * 0.5;  // typical orbital term
    std::int64_t contacts = 0;
    for (int s = 0; s < 200; ++s) {
        dem.advance(p, b, kDt, Vec::Zero());
        contacts += dem.stats().contacts_last;
    }
    EXPECT_GT(contacts, 0);
    EXPECT_LT(std::abs(angular() - l0), 1e-10 * scale);
}

TEST(DemCollision, AccelerationCapLimitsContactAcceleration) {
    // Paper: 10 G cap. Two pumice bodies meeting at 2 m/s decelerate at about 26 G each with
    // k = 1 N/mm.
    for (double cap : {0.0, 10 * kG}) {
        Particles p;
        RigidBodies b;
        b.add(p, make_shape("plus", kL0), Vec(0, 0.1), 0, kPumice, kParticleMass);
        b.add(p, make_shape("plus", kL0), Vec(3 * kL0 + 1e-3, 0.1), 0, kPumice, kParticleMass);
        b.vc[0] = Vec(1.0, 0);
        b.vc[1] = Vec(-1.0, 0);
        DemOptions opt;
        opt.body_floor = false;
        opt.max_accel = cap;
        DemSubstepper dem({}, {}, opt, kL0);
        double a_max = 0;
        for (int s = 0; s < 200; ++s) {
            const Vec v0 = b.vc[0];
            dem.advance(p, b, kDt, Vec::Zero());
            a_max = std::max(a_max, (b.vc[0] - v0).norm() / kDt);
        }
        // Separation speed after the contact over the closing speed (2 m/s): the input
        // restitution 0.2 uncapped; capped at 10 G the bodies stay in each other (what the
        // README says of dem.accel_cap).
        const double rebound = (b.vc[1] - b.vc[0]).x() / 2.0;
        if (cap > 0) {
            EXPECT_LE(a_max, cap * (1 + 1e-12));
            EXPECT_GT(a_max, 0.99 * cap);
            EXPECT_LT(std::abs(rebound), 0.02) << rebound;
        } else {
            EXPECT_GT(a_max, 20 * kG);
            EXPECT_NEAR(rebound, 0.2, 0.01);
        }
    }
}

TEST(DemCollision, MembersOfOneBodyDoNotTouchThemselves) {
    // Member centres of one body are exactly l0 apart: no self contact, free motion is uniform.
    Particles p;
    RigidBodies b;
    b.add(p, make_shape("disc", kL0, 2 * kL0), Vec(0, 0.1), 0, kPumice, kParticleMass);
    b.vc[0] = Vec(0.3, 0.2);
    b.omega[0] = 4;
    DemOptions opt;
    opt.body_floor = false;
    DemSubstepper dem({}, {}, opt, kL0);
    for (int s = 0; s < 100; ++s) dem.advance(p, b, kDt, Vec::Zero());
    EXPECT_EQ(dem.stats().contacts_last, 0);
    EXPECT_LT((b.vc[0] - Vec(0.3, 0.2)).norm(), 1e-15);
    EXPECT_LT((b.xc[0] - Vec(0.3 * 0.05, 0.1 + 0.2 * 0.05)).norm(), 1e-12);
    EXPECT_NEAR(std::remainder(b.angle[0] - 4 * 0.05, 2 * std::numbers::pi), 0, 1e-12);
}

// dem.contact_diameter: members touch when closer than it (and the bed within half of it).
// Two single-particle bodies at rest 1.1 l0 apart, and one 0.55 l0 over the bed: apart with the
// paper's diameter (l0), pushed apart by the springs with 1.2 l0. Oracle: the overlap's sign.
TEST(DemContact, ContactDiameterSetsWhereBodiesAndTheBedTouch) {
    for (double dc : {1.0, 1.2}) {
        Particles p;
        RigidBodies b;
        b.add(p, make_shape("single", kL0), Vec(0.0, 0.1), 0, kPumice, kParticleMass);
        b.add(p, make_shape("single", kL0), Vec(1.1 * kL0, 0.1), 0, kPumice, kParticleMass);
        b.add(p, make_shape("single", kL0), Vec(0.05, 0.55 * kL0), 0, kPumice, kParticleMass);
        DemOptions opt;
        opt.contact_diameter = dc * kL0;
        DemSubstepper dem({}, FloorParams{}, opt, kL0);
        dem.advance(p, b, kDt, Vec::Zero());
        if (dc == 1.0) {
            EXPECT_EQ(dem.stats().contacts_last, 0);
            for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(b.vc[k].norm(), 0.0) << k;
        } else {
            EXPECT_EQ(dem.stats().contacts_last, 2);
            EXPECT_LT(b.vc[0].x(), 0.0);  // pushed apart along x
            EXPECT_GT(b.vc[1].x(), 0.0);
            EXPECT_GT(b.vc[2].y(), 0.0);  // pushed off the bed
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Floor and walls

TEST(DemFloor, BounceFromTheBedHasTheFloorRestitution) {
    for (double e : {0.2, 0.5, 0.9}) {
        Particles p;
        RigidBodies b;
        b.add(p, make_shape("single", kL0), Vec(0, 0.5 * kL0 + 1e-3), 0, kPumice, kParticleMass);
        b.vc[0] = Vec(0, -0.5);
        FloorParams f;
        f.restitution = e;
        DemSubstepper dem({}, f, DemOptions{}, kL0);
        bool touched = false;
        for (int s = 0; s < 1000; ++s) {
            dem.advance(p, b, kDt, Vec::Zero());
            touched = touched || dem.stats().contacts_last > 0;
            if (touched && dem.stats().contacts_last == 0) break;
        }
        EXPECT_NEAR(b.vc[0][1] / 0.5, e, 0.05 * e);
    }
}

TEST(DemFloor, EndWallsKeepBodiesInside) {
    Particles p;
    RigidBodies b;
    b.add(p, make_shape("plus", kL0), Vec(0.05, 0.05), 0, kPumice, kParticleMass);
    b.vc[0] = Vec(0.3, 0);
    FloorParams f;
    f.end_walls = {{0.0, +1, "upstream"}, {0.1, -1, "end"}};
    f.restitution = 0.5;
    DemSubstepper dem({}, f, DemOptions{}, kL0);
    double x_max = 0;
    for (int s = 0; s < 400; ++s) {
        dem.advance(p, b, kDt, Vec::Zero());
        x_max = std::max(x_max, b.xc[0][0]);
    }
    // Bounced off the x = 0.1 wall with e = 0.5: now moving towards -x at 0.15 m/s ...
    EXPECT_NEAR(b.vc[0][0], -0.15, 0.05 * 0.15);
    EXPECT_EQ(dem.stats().contacts_last, 0);
    // ... after an overlap below the undamped oscillator's amplitude v / sqrt(k / M).
    const double amplitude = 0.3 / std::sqrt(1000.0 / b.mass[0]);
    const double tip_overlap = x_max + kL0 - (0.1 - 0.5 * kL0);
    EXPECT_GT(tip_overlap, 0.0);
    EXPECT_LT(tip_overlap, amplitude);
}

struct Slide {
    double accel = 0;  // along x, measured over [0.4 s, 1.2 s]
    double drift = 0;  // |x(1.2 s) - x(0.2 s)|
};

Slide incline(const std::string& shape, double theta, double mu, double y_offset = 0.0) {
    Particles p;
    RigidBodies b;
    const auto s = make_shape(shape, kL0);
    double y_min = 0;
    for (const auto& q : s) y_min = std::min(y_min, q[1]);
    // Lowest particles touching the bed surface y = 0.
    b.add(p, s, Vec(0, 0.5 * kL0 - y_min + y_offset), 0, kPumice, kParticleMass);
    FloorParams f;
    f.mu = mu;
    DemSubstepper dem({}, f, DemOptions{}, kL0);
    const Vec g = kG * Vec(std::sin(theta), -std::cos(theta));
    Slide out;
    double v04 = 0, x02 = 0;
    const int steps = static_cast<int>(std::lround(1.2 / kDt));
    for (int step = 1; step <= steps; ++step) {
        dem.advance(p, b, kDt, g);
        if (step == static_cast<int>(std::lround(0.2 / kDt))) x02 = b.xc[0][0];
        if (step == static_cast<int>(std::lround(0.4 / kDt))) v04 = b.vc[0][0];
    }
    out.accel = (b.vc[0][0] - v04) / 0.8;
    out.drift = std::abs(b.xc[0][0] - x02);
    return out;
}

TEST(DemFloor, BlockSlidesDownTheInclineWithCoulombFriction) {
    // tan 30 deg = 0.577 > mu = 0.5: a = g (sin th - mu cos th) = 0.657 m/s^2.
    const double th = deg(30), mu = 0.5;
    const double expect = kG * (std::sin(th) - mu * std::cos(th));
    for (const char* shape : {"single", "line3", "plus", "square2x2"}) {
        const Slide r = incline(shape, th, mu);
        EXPECT_NEAR(r.accel, expect, 0.02 * expect) << shape;
    }
    // Steeper, lower friction, dropped from 1 mm.
    const double th2 = deg(45), mu2 = 0.2;
    const double expect2 = kG * (std::sin(th2) - mu2 * std::cos(th2));
    EXPECT_NEAR(incline("plus", th2, mu2, 1e-3).accel, expect2, 0.02 * expect2);
}

TEST(DemFloor, BlockStaysPutWhenTanThetaIsBelowMu) {
    for (const char* shape : {"single", "line3", "plus"}) {
        EXPECT_LT(incline(shape, deg(20), 0.5).drift, 1e-4) << shape;  // tan 20 = 0.36 < 0.5
        EXPECT_LT(incline(shape, deg(8), 10.0).drift, 1e-4) << shape;  // paper: 8 deg, mu 10
    }
}

// ---------------------------------------------------------------------------------------------
// Sub-step count and cost

TEST(DemSubsteps, AdaptiveCountResolvesTheShortestContact) {
    Particles p;
    RigidBodies b;
    b.add(p, make_shape("plus", kL0), Vec(0, 0.1), 0, kPumice, kParticleMass);
    b.add(p, make_shape("single", kL0), Vec(0.1, 0.1), 0, kPumice, kParticleMass);
    const double m_min = kParticleMass;
    DemOptions opt;
    DemSubstepper dem({}, {}, opt, kL0);
    // Two lightest bodies colliding: m_eff = m_min / 2, contact duration pi sqrt(m_eff / k).
    const double t_c = std::numbers::pi * std::sqrt(0.5 * m_min / 1000.0);
    EXPECT_EQ(dem.substeps_for(kDt, b), static_cast<int>(std::ceil(kDt / (0.01 * t_c))));
    opt.body_body = false;  // only the bed: m_eff = m_min
    const double t_c_floor = std::numbers::pi * std::sqrt(m_min / 1000.0);
    EXPECT_EQ(DemSubstepper({}, {}, opt, kL0).substeps_for(kDt, b),
              static_cast<int>(std::ceil(kDt / (0.01 * t_c_floor))));
    EXPECT_EQ(DemSubstepper({}, {}, opt, kL0).substeps_for(1e-9, b), 1);
    opt.mode = "fixed";
    EXPECT_EQ(DemSubstepper({}, {}, opt, kL0).substeps_for(kDt, b), 100);
}

// Two bodies of 1e-12 kg overlapping by half a diameter: the first sub-step's spring throws them
// ~87 m. The sub-steps stop there (a body flung 50 l0 within one step), and the solver's checks
// after the step stop the run; going on sized the contact grid to the bodies' spread (bodies
// 1e-8 as dense as air asked for gigabytes and died of std::bad_alloc, 2026-12-24).
TEST(DemSubsteps, AFlungBodyEndsTheSubSteps) {
    Particles p;
    RigidBodies b;
    const double m = 1e-12;
    b.add(p, make_shape("single", kL0), Vec(0, 0.1), 0, kPumice, m);
    b.add(p, make_shape("single", kL0), Vec(0.5 * kL0, 0.1), 0, kPumice, m);
    DemOptions opt;
    opt.mode = "fixed";  // 100 sub-steps of h = dt / 100
    opt.body_floor = false;
    DemSubstepper dem({}, {}, opt, kL0);
    const Vec start = b.xc[0];
    dem.advance(p, b, kDt, Vec::Zero());
    const double h = kDt / 100, first = h * h * 1000.0 * 0.5 * kL0 / m;  // h^2 k dn / m
    const double travel = (b.xc[0] - start).norm();
    EXPECT_TRUE(std::isfinite(travel));
    EXPECT_GT(travel, 50 * kL0);
    EXPECT_LT(travel, 3 * first) << "the sub-steps went on after the body was flung";
}

// 80 plus-bodies (the paper's Case B deposit) dropped into a box on the 8 degree flume and left
// to settle; then the cost of advance() for fixed 100 and adaptive sub-stepping.
TEST(DemPile, EightyPlusBodiesSettleAndAreCarriedByTheirSupports) {
    const double th = deg(8);
    const Vec g = kG * Vec(std::sin(th), -std::cos(th));
    // 10 columns x 8 rows, 1 mm apart, jittered sideways: small drops. (With k = 1 N/mm a body
    // hitting another at 2 m/s, a 20 cm free fall, overlaps by more than l0.)
    const double width = 0.23;
    Particles p;
    RigidBodies b;
    std::mt19937 rng(2011);
    std::uniform_real_distribution<double> jitter(-0.001, 0.001);
    for (int row = 0; row < 8; ++row)
        for (int col = 0; col < 10; ++col)
            b.add(p, make_shape("plus", kL0),
                  Vec(0.0115 + 0.023 * col + jitter(rng), 0.0115 + 0.022 * row), 0, kPumice,
                  kParticleMass);
    FloorParams f;  // paper: k = 1 N/mm, mu = 10; frictionless end walls
    f.end_walls = {{0.0, +1, "upstream"}, {width, -1, "end"}};
    DemSubstepper settle({}, f, DemOptions{}, kL0);
    // The columns compress (k = 1 N/mm: 8 bodies of 28 g squeeze the bottom contact by 2 mm),
    // buckle and collapse into a heap; by 4 s it is at rest.
    for (int s = 0; s < static_cast<int>(4.0 / kDt); ++s) settle.advance(p, b, kDt, g);
    double v_max = 0, m_total = 0;
    for (std::size_t k = 0; k < b.count(); ++k) {
        v_max = std::max(v_max, b.vc[k].norm());
        m_total += b.mass[k];
    }
    EXPECT_LT(v_max, 1e-3);
    // At rest the bed and walls carry the whole weight.
    Vec support = Vec::Zero();
    for (const auto& fs : settle.surface_forces()) support += fs;
    EXPECT_LT((support - m_total * g).norm(), 0.01 * m_total * kG);
    EXPECT_LT(settle.stats().max_overlap_ratio, 1.0);  // no body passed through another

    std::printf("[ info ] pile: %zu bodies, %lld contacts, max overlap %.3f l0, %lld rebuilds\n",
                b.count(), static_cast<long long>(settle.stats().contacts_last),
                settle.stats().max_overlap_ratio,
                static_cast<long long>(settle.stats().list_rebuilds));
    for (const char* mode : {"fixed", "adaptive"}) {
        DemOptions opt;
        opt.mode = mode;
        Particles pt = p;
        RigidBodies bt = b;
        DemSubstepper dem = settle;  // with the settled contact history
        dem.set_options(opt);
        dem.advance(pt, bt, kDt, g);  // warm-up
        const int calls = 400;
        const auto t0 = std::chrono::steady_clock::now();
        for (int s = 0; s < calls; ++s) dem.advance(pt, bt, kDt, g);
        const double us =
            std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0)
                .count() /
            calls;
        std::printf(
            "[ info ] advance(dt = %.1e s), %-8s: %3d sub-steps, %8.1f us per call, "
            "%.3f us per sub-step\n",
            kDt, mode, dem.stats().substeps_last, us, us / dem.stats().substeps_last);
        double v = 0;
        for (std::size_t k = 0; k < bt.count(); ++k) v = std::max(v, bt.vc[k].norm());
        EXPECT_LT(v, 1e-3) << mode;  // still at rest
    }
    // The coupled solver's sequence with gravity in the "MPS part" (v += g dt, x += v dt,
    // restoration), then the DEM with mps_moved_bodies: the pile stays where it is.
    DemSubstepper coupled = settle;
    DemOptions opt;
    opt.mps_moved_bodies = true;
    coupled.set_options(opt);
    const std::vector<Vec> x0 = b.xc;
    for (int s = 0; s < static_cast<int>(1.0 / kDt); ++s) {
        for (std::size_t i = 0; i < p.size(); ++i) {
            p.v[i] += kDt * g;
            p.x[i] += kDt * p.v[i];
        }
        restore_rigid_bodies(p, b, kDt);
        coupled.advance(p, b, kDt, Vec::Zero());
    }
    double moved = 0;
    for (std::size_t k = 0; k < b.count(); ++k) moved = std::max(moved, (b.xc[k] - x0[k]).norm());
    EXPECT_LT(moved, 1e-5);
}

}  // namespace
}  // namespace surge::sim

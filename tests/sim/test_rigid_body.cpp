// Body shapes and Koshizuka's passively moving solid model (restore_rigid_bodies).
// Oracles: geometry of the paper's body (Fig. 10), conservation of linear and angular
// momentum, torque-free rotation at constant omega, rigidity of the restored shape.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "sim/body_shapes.hpp"
#include "sim/rigid_body.hpp"

using ::testing::HasSubstr;

namespace surge::sim {
namespace {

constexpr double kL0 = 0.007;
constexpr double kPumice = 1140.0;                           // kg/m^3
constexpr double kParticleMass = kPumice * kL0 * kL0 * 0.1;  // 0.1 m channel width

Vec mean_of(const std::vector<Vec>& v) {
    Vec m = Vec::Zero();
    for (const auto& q : v) m += q;
    return m / static_cast<double>(v.size());
}

TEST(BodyShapes, PlusIsThePapersFiveParticleBody21mmAcross) {
    const auto s = make_shape("plus", kL0);
    ASSERT_EQ(s.size(), 5u);
    double lo = 1e9, hi = -1e9;
    for (const auto& q : s) {
        lo = std::min(lo, q[0] - 0.5 * kL0);
        hi = std::max(hi, q[0] + 0.5 * kL0);
    }
    EXPECT_NEAR(hi - lo, 0.021, 1e-12);  // 3 l0 = 21 mm
    EXPECT_LT(mean_of(s).norm(), 1e-18);
    EXPECT_EQ(check_shape(s, kL0), "");
}

TEST(BodyShapes, AllNamedShapesAreCentredAndValid) {
    for (const auto& name : shape_names()) {
        const auto s = make_shape(name, kL0, 2.0 * kL0);
        EXPECT_LT(mean_of(s).norm(), 1e-15) << name;
        EXPECT_EQ(check_shape(s, kL0), "") << name;
    }
    EXPECT_EQ(make_shape("single", kL0).size(), 1u);
    EXPECT_EQ(make_shape("line3", kL0).size(), 3u);
    EXPECT_EQ(make_shape("square2x2", kL0).size(), 4u);
    // Lattice points with i^2 + j^2 <= 4: 1 + 4 + 4 + 4 = 13 (centre, axes at 1 and 2, diagonals).
    EXPECT_EQ(make_shape("disc", kL0, 2.0 * kL0).size(), 13u);
    EXPECT_EQ(make_shape("disc", kL0, 0.4 * kL0).size(), 1u);
}

TEST(BodyShapes, BadNamesAndRadiiThrow) {
    EXPECT_THROW(make_shape("triangle", kL0), std::invalid_argument);
    EXPECT_THROW(make_shape("disc", kL0), std::invalid_argument);
    EXPECT_THROW(make_shape("plus", 0.0), std::invalid_argument);
}

TEST(BodyShapes, CheckShapeRejectsEmptyOverlappingAndDisconnected) {
    EXPECT_NE(check_shape({}, kL0), "");
    const std::string dup = check_shape({Vec(0, 0), Vec(0, 0)}, kL0);
    EXPECT_THAT(dup, HasSubstr("overlap"));
    EXPECT_NE(check_shape({Vec(0, 0), Vec(0.3 * kL0, 0)}, kL0), "");
    const std::string apart = check_shape({Vec(0, 0), Vec(kL0, 0), Vec(3 * kL0, 0)}, kL0);
    EXPECT_THAT(apart, HasSubstr("not connected"));
    // A diagonal neighbour (sqrt 2 l0 < 1.5 l0) connects.
    EXPECT_EQ(check_shape({Vec(0, 0), Vec(kL0, kL0)}, kL0), "");
}

TEST(RigidBodies, AddAppendsRigidParticlesWithMassAndInertia) {
    Particles p;
    p.add(Vec(1, 1), Kind::Fluid);
    RigidBodies b;
    const auto id = b.add(p, make_shape("plus", kL0), Vec(0.1, 0.05), 0.3, kPumice, kParticleMass);
    EXPECT_EQ(id, 0u);
    ASSERT_EQ(p.size(), 6u);
    for (std::size_t i = 1; i < 6; ++i) {
        EXPECT_EQ(p.kind[i], Kind::Rigid);
        EXPECT_EQ(p.body[i], 0);
    }
    EXPECT_DOUBLE_EQ(b.mass[0], 5 * kParticleMass);
    EXPECT_NEAR(b.inertia[0], 4 * kParticleMass * kL0 * kL0, 1e-20);  // four arms at l0
    Vec centre = Vec::Zero();
    for (std::size_t i = 1; i < 6; ++i) centre += p.x[i] / 5.0;
    EXPECT_LT((centre - Vec(0.1, 0.05)).norm(), 1e-15);
    // Offsets not centred on their mean: the body is still placed by its centre of mass.
    b.add(p, {Vec(0, 0), Vec(kL0, 0)}, Vec(0, 0), 0, kPumice, kParticleMass);
    EXPECT_LT((p.x[6] + p.x[7]).norm(), 1e-18);
    EXPECT_THROW(b.add(p, {}, Vec(0, 0), 0, kPumice, kParticleMass), std::invalid_argument);
    EXPECT_THROW(b.add(p, {Vec(0, 0)}, Vec(0, 0), 0, kPumice, 0.0), std::invalid_argument);
}

struct Momenta {
    Vec linear;
    double angular;  // about the origin
};

Momenta member_momenta(const Particles& p, const RigidBodies& b, std::size_t body) {
    const double m = b.particle_mass(body);
    Momenta out{Vec::Zero(), 0.0};
    for (std::uint32_t k = b.member_off[body]; k < b.member_off[body + 1]; ++k) {
        const auto i = b.members[k];
        out.linear += m * p.v[i];
        out.angular += m * cross(p.x[i], p.v[i]);
    }
    return out;
}

TEST(RestoreRigidBodies, ConservesLinearAndAngularMomentumOfTheCandidates) {
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, 1.0);
    Particles p;
    RigidBodies b;
    for (const char* name : {"plus", "line3", "square2x2", "single"})
        b.add(p, make_shape(name, kL0), Vec(noise(rng), noise(rng)) * 0.05, noise(rng), kPumice,
              kParticleMass);
    for (std::size_t body = 0; body < b.count(); ++body) {
        b.vc[body] = Vec(0.3, -0.2);
        b.omega[body] = 2.0;
    }
    set_body_particles(p, b);
    // Fluid-step candidates: each member gets its own, non-rigid velocity change and move.
    for (std::size_t i = 0; i < p.size(); ++i) {
        p.v[i] += Vec(noise(rng), noise(rng)) * 0.1;
        p.x[i] += 1e-3 * p.v[i] + Vec(noise(rng), noise(rng)) * 1e-5;
    }
    std::vector<Momenta> before;
    for (std::size_t body = 0; body < b.count(); ++body)
        before.push_back(member_momenta(p, b, body));
    restore_rigid_bodies(p, b, 1e-3);
    for (std::size_t body = 0; body < b.count(); ++body) {
        const Momenta after = member_momenta(p, b, body);
        const Vec body_momentum = b.mass[body] * b.vc[body];
        const double scale = before[body].linear.norm();
        EXPECT_LT((body_momentum - before[body].linear).norm(), 1e-12 * scale) << body;
        EXPECT_LT((after.linear - before[body].linear).norm(), 1e-12 * scale) << body;
        if (b.size_of(body) > 1) {  // a lone particle has no spin; its L is orbital only
            const double body_l =
                b.mass[body] * cross(b.xc[body], b.vc[body]) + b.inertia[body] * b.omega[body];
            const double l_scale = std::abs(before[body].angular);
            EXPECT_LT(std::abs(body_l - before[body].angular), 1e-12 * l_scale) << body;
            EXPECT_LT(std::abs(after.angular - before[body].angular), 1e-12 * l_scale) << body;
        }
    }
}

TEST(RestoreRigidBodies, TorqueFreeBodySpinsAtConstantRate) {
    // Candidates from a rigid motion (x += v dt, v unchanged): no torque acts, so omega stays
    // constant and the angle grows as omega t; the centre moves uniformly.
    Particles p;
    RigidBodies b;
    b.add(p, make_shape("plus", kL0), Vec(0, 0), 0.0, kPumice, kParticleMass);
    b.vc[0] = Vec(0.5, 0.1);
    b.omega[0] = 30.0;
    set_body_particles(p, b);
    const double dt = 1e-4;
    const int steps = 2000;
    for (int s = 0; s < steps; ++s) {
        for (std::size_t i = 0; i < p.size(); ++i) p.x[i] += dt * p.v[i];
        restore_rigid_bodies(p, b, dt);
    }
    const double t = steps * dt;
    EXPECT_NEAR(b.omega[0], 30.0, 1e-9);
    EXPECT_NEAR(std::remainder(b.angle[0] - 30.0 * t, 2 * std::numbers::pi), 0.0, 1e-9);
    EXPECT_LT((b.xc[0] - Vec(0.5, 0.1) * t).norm(), 1e-12);
    EXPECT_LT((b.vc[0] - Vec(0.5, 0.1)).norm(), 1e-12);
}

TEST(RestoreRigidBodies, ShapeIsPreservedOver10000PerturbedSteps) {
    std::mt19937 rng(11);
    std::normal_distribution<double> noise(0.0, 1.0);
    Particles p;
    RigidBodies b;
    b.add(p, make_shape("disc", kL0, 2 * kL0), Vec(0.2, 0.1), 0.4, kPumice, kParticleMass);
    b.vc[0] = Vec(1.0, -0.5);
    b.omega[0] = 50.0;
    set_body_particles(p, b);
    const std::size_t n = p.size();
    std::vector<double> d0;
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = i + 1; j < n; ++j) d0.push_back((p.x[i] - p.x[j]).norm());
    const double dt = 2e-4;
    for (int s = 0; s < 10000; ++s) {
        for (std::size_t i = 0; i < n; ++i) {
            p.v[i] += Vec(noise(rng), noise(rng)) * 0.05;
            p.x[i] += dt * p.v[i] + Vec(noise(rng), noise(rng)) * 2e-5;
        }
        restore_rigid_bodies(p, b, dt);
    }
    double worst = 0;
    std::size_t q = 0;
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = i + 1; j < n; ++j, ++q)
            worst = std::max(worst, std::abs((p.x[i] - p.x[j]).norm() - d0[q]) / d0[q]);
    EXPECT_LT(worst, 1e-9);
    // Velocities are those of the rigid motion.
    for (std::size_t i = 0; i < n; ++i) {
        const Vec expect = b.vc[0] + omega_cross(b.omega[0], p.x[i] - b.xc[0]);
        EXPECT_LT((p.v[i] - expect).norm(), 1e-12);
    }
}

}  // namespace
}  // namespace surge::sim

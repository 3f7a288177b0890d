// Lattice consistency of the MPS operators: PND = n0 in the bulk, and the Laplacian and gradient
// models exact for quadratic / linear fields on the lattice (analytic oracles).
#include <gtest/gtest.h>

#include <cmath>

#include "sim/mps_kernel.hpp"
#include "sim/neighbor_grid.hpp"

using namespace surge::sim;

namespace {

// Reproducible uniform numbers in [0, 1) (a linear congruential generator).
struct Uniform {
    std::uint32_t seed;
    explicit Uniform(std::uint32_t s) : seed(s) {}
    double operator()() {
        seed = seed * 1664525u + 1013904223u;
        return (seed >> 8) / double(1 << 24);
    }
};
struct Lattice {
    std::vector<Vec> x;
    std::uint32_t centre = 0;
};
Lattice square(int half, double l0, Vec shift = Vec::Zero()) {
    Lattice L;
    for (int i = -half; i <= half; ++i)
        for (int j = -half; j <= half; ++j) {
            if (i == 0 && j == 0) L.centre = static_cast<std::uint32_t>(L.x.size());
            L.x.push_back(shift + Vec(i * l0, j * l0));
        }
    return L;
}
}  // namespace

TEST(MpsKernel, WeightIsZeroOutsideRadius) {
    EXPECT_DOUBLE_EQ(weight(1.0, 3.1), 2.1);
    EXPECT_DOUBLE_EQ(weight(3.1, 3.1), 0.0);
    EXPECT_DOUBLE_EQ(weight(4.0, 3.1), 0.0);
    EXPECT_DOUBLE_EQ(weight(0.0, 3.1), 0.0);
}

TEST(MpsKernel, LatticeConstantsMatchHandCount) {
    // re = 2.1 l0 on the square lattice: 4 at l0, 4 at sqrt2 l0, 4 at 2 l0 (20 neighbours
    // within 2.1 l0? no: 2.1 > 2 but < sqrt5 = 2.236 -> 12 neighbours).
    const auto c = lattice_constants(1.0, 2.1);
    EXPECT_EQ(c.neighbours, 12);
    const double n0 = 4 * (2.1 - 1) + 4 * (2.1 / std::sqrt(2.0) - 1) + 4 * (2.1 / 2 - 1);
    EXPECT_NEAR(c.n0, n0, 1e-12);
}

// The operator formulas with this kernel, lattice_constants' lambda and n0 and the neighbour
// list: exact for a quadratic field's Laplacian and a linear field's gradient on the lattice.
// The solver's own loops over its pair list (Solver::explicit_part, pressure_gradient) are
// checked through the runs: the hydrostatic tank's pressure and wall load, the films on the
// bed (test_walls.cpp), the dam break against Martin & Moyce.
TEST(MpsKernel, PndEqualsN0AndTheOperatorFormulasAreExactOnLattice) {
    const double l0 = 0.01, re = 3.1 * l0;
    const auto c = lattice_constants(l0, re);
    const Lattice L = square(6, l0, Vec(0.3, -0.2));
    std::vector<std::uint32_t> ids(L.x.size());
    for (std::uint32_t i = 0; i < ids.size(); ++i) ids[i] = i;
    NeighborList nl;
    nl.build(L.x, ids, re, 1);
    const std::uint32_t i = L.centre;
    auto f = [](const Vec& p) { return 3.0 * p.x() * p.x() + 2.0 * p.y() * p.y() - p.x() * p.y() + 5 * p.x(); };
    auto g = [](const Vec& p) { return 4.0 * p.x() - 7.0 * p.y() + 1.0; };
    double n = 0, lap = 0;
    Vec grad = Vec::Zero();
    for (auto q = nl.begin(i); q < nl.end(i); ++q) {
        const auto j = nl[q];
        const Vec r = L.x[j] - L.x[i];
        const double w = weight(r.norm(), re);
        n += w;
        lap += (f(L.x[j]) - f(L.x[i])) * w;
        grad += (g(L.x[j]) - g(L.x[i])) * r / r.squaredNorm() * w;
    }
    EXPECT_NEAR(n, c.n0, 1e-12 * c.n0);
    lap *= 2.0 * kDim / (c.lambda * c.n0);
    grad *= kDim / c.n0;
    EXPECT_NEAR(lap, 2 * 3.0 + 2 * 2.0, 1e-9);  // lap f = 6 + 4
    EXPECT_NEAR(grad.x(), 4.0, 1e-9);
    EXPECT_NEAR(grad.y(), -7.0, 1e-9);
}

TEST(NeighborList, FindsExactlyThePairsWithinRadius) {
    std::vector<Vec> x;
    Uniform rnd(12345);
    for (int k = 0; k < 400; ++k) x.push_back(Vec(rnd(), 0.5 * rnd()));
    std::vector<std::uint32_t> ids;
    for (std::uint32_t k = 0; k < x.size(); k += 1) ids.push_back(k);
    NeighborList nl;
    nl.build(x, ids, 0.07, 2);
    for (std::uint32_t i = 0; i < x.size(); ++i) {
        std::vector<std::uint32_t> want, got;
        for (std::uint32_t j = 0; j < x.size(); ++j)
            if (j != i && (x[j] - x[i]).norm() < 0.07) want.push_back(j);
        for (auto q = nl.begin(i); q < nl.end(i); ++q) got.push_back(nl[q]);
        std::sort(got.begin(), got.end());
        EXPECT_EQ(got, want) << "particle " << i;
    }
}

TEST(NeighborList, OwnersGetListsOfAllGriddedParticles) {
    std::vector<Vec> x;
    for (int a = 0; a < 20; ++a)
        for (int b = 0; b < 10; ++b) x.push_back(Vec(0.01 * a, 0.01 * b));
    std::vector<std::uint32_t> ids, owners;
    for (std::uint32_t k = 0; k < x.size(); ++k) {
        ids.push_back(k);
        if (k % 3 == 0) owners.push_back(k);
    }
    NeighborList all, some;
    all.build(x, ids, 0.031, 1);
    some.build(x, ids, owners, 0.031, 2);
    for (std::uint32_t i = 0; i < x.size(); ++i) {
        if (i % 3 != 0) {
            EXPECT_EQ(some.begin(i), some.end(i)) << "non-owner " << i << " has a list";
            continue;
        }
        std::vector<std::uint32_t> a, s;
        for (auto q = all.begin(i); q < all.end(i); ++q) a.push_back(all[q]);
        for (auto q = some.begin(i); q < some.end(i); ++q) s.push_back(some[q]);
        EXPECT_EQ(a, s) << "owner " << i;
    }
}

TEST(CellGrid, AnyCandidateMatchesBruteForceAndSkipsFarPoints) {
    std::vector<Vec> x;
    Uniform rnd(777);
    for (int k = 0; k < 300; ++k) x.push_back(Vec(0.3 + 0.4 * rnd(), 0.2 * rnd()));
    std::vector<std::uint32_t> ids;
    for (std::uint32_t k = 0; k < x.size(); ++k) ids.push_back(k);
    const double r = 0.05;
    CellGrid g;
    g.build(x, ids, 0.5 * r);
    int tests = 0, hits = 0;
    for (double px = -0.2; px <= 1.2; px += 0.013)
        for (double py = -0.3; py <= 0.5; py += 0.011) {
            const Vec p(px, py);
            bool want = false;
            for (const Vec& q : x) want = want || (q - p).norm() < r;
            int tested = 0;
            const bool got = g.any_candidate(p, r, [&](std::uint32_t j) {
                ++tested;
                return (x[j] - p).norm() < r;
            });
            EXPECT_EQ(got, want) << "at (" << px << ", " << py << ")";
            // Points farther than r + one cell outside the particles' box test no candidate.
            const double m = 1.5 * r + 1e-9;
            if (px < 0.3 - m || px > 0.7 + m || py < -m || py > 0.2 + m) {
                EXPECT_EQ(tested, 0) << "at (" << px << ", " << py << ")";
            }
            ++tests;
            hits += got;
        }
    EXPECT_GT(hits, 100);
    EXPECT_GT(tests - hits, 100);
}

// A crushed cluster: more neighbours than a row's slot in the one-pass build (which then counts
// first), including two particles at the same point (a neighbour at distance 0).
TEST(NeighborList, CrushedClusterTakesTheCountingPathAndStaysExact) {
    std::vector<Vec> x;
    Uniform rnd(777);
    for (int k = 0; k < 300; ++k) x.push_back(Vec(rnd(), 0.5 * rnd()));
    for (int k = 0; k < 120; ++k) x.push_back(Vec(0.5 + 0.01 * rnd(), 0.25 + 0.01 * rnd()));
    x.push_back(x.back());
    std::vector<std::uint32_t> ids;
    for (std::uint32_t k = 0; k < x.size(); ++k) ids.push_back(k);
    NeighborList nl;
    nl.build(x, ids, 0.07, 2);
    std::size_t longest = 0;
    for (std::uint32_t i = 0; i < x.size(); ++i) {
        std::vector<std::uint32_t> want, got;
        for (std::uint32_t j = 0; j < x.size(); ++j)
            if (j != i && (x[j] - x[i]).squaredNorm() < 0.07 * 0.07) want.push_back(j);
        for (auto q = nl.begin(i); q < nl.end(i); ++q) got.push_back(nl[q]);
        longest = std::max(longest, got.size());
        std::sort(got.begin(), got.end());
        EXPECT_EQ(got, want) << "particle " << i;
    }
    EXPECT_GT(longest, 48u);  // past the slot of 8 (r / (r/2))^2 + 16 = 48
}

// The pair rows keep the list's order, drop what lies at or beyond the radius and what sits at
// distance 0, and carry |r_ij| and w(|r_ij|, radius) as computed one pair at a time.
TEST(PairList, RowsAreTheListsNeighboursWithinTheRadiusInOrder) {
    std::vector<Vec> x;
    Uniform rnd(4242);
    for (int k = 0; k < 400; ++k) x.push_back(Vec(rnd(), 0.5 * rnd()));
    x.push_back(x[17]);  // a twin of particle 17
    std::vector<std::uint32_t> ids;
    for (std::uint32_t k = 0; k < x.size(); ++k) ids.push_back(k);
    NeighborList nl;
    nl.build(x, ids, 0.08, 2);
    PairList pairs;
    const double re = 0.06;
    pairs.build(x, nl, ids, re, 2);
    for (std::uint32_t i = 0; i < x.size(); ++i) {
        std::vector<std::uint32_t> want_j;
        std::vector<double> want_d, want_w;
        for (auto q = nl.begin(i); q < nl.end(i); ++q) {
            const std::uint32_t j = nl[q];
            const double d2 = (x[j] - x[i]).squaredNorm();
            if (d2 >= re * re || d2 == 0.0) continue;
            want_j.push_back(j);
            want_d.push_back(std::sqrt(d2));
            want_w.push_back(re / std::sqrt(d2) - 1.0);
        }
        ASSERT_EQ(pairs.end(i) - pairs.begin(i), want_j.size()) << "particle " << i;
        for (std::size_t k = 0; k < want_j.size(); ++k) {
            const auto q = pairs.begin(i) + static_cast<std::uint32_t>(k);
            EXPECT_EQ(pairs.j(q), want_j[k]);
            EXPECT_EQ(pairs.d(q), want_d[k]);  // exactly: the same operations
            EXPECT_EQ(pairs.w(q), want_w[k]);
        }
    }
}

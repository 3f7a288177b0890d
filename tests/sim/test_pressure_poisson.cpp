// The PPE solver on a small system with a known solution: a patch of lattice particles with a
// Dirichlet ring, b = A p_true for a chosen p_true, solved from zero with both preconditioners.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/mps_kernel.hpp"
#include "sim/pressure_poisson.hpp"
#include "tests/sim/run_files.hpp"

using namespace surge::sim;

namespace {
struct Patch {
    std::vector<Vec> x;
    std::vector<std::int32_t> role;
    std::vector<std::uint32_t> rows;
    NeighborList nl;
    PairList pairs;
};
// An n x m lattice; the two outer rows are Dirichlet all round (ring) or only at the top, like
// a free surface over a flow bed (the other sides then have no neighbours: zero flux).
// shift moves the whole lattice.
Patch make_patch(int n, int m, double l0, double re, bool ring = true, Vec shift = Vec::Zero()) {
    Patch P;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < m; ++j) {
            P.x.push_back(Vec(i * l0, j * l0) + shift);
            const bool top = j >= m - 2;
            const bool dirichlet = top || (ring && (i < 2 || j < 2 || i >= n - 2));
            P.role.push_back(dirichlet ? kPpeDirichlet : 0);
        }
    for (std::uint32_t i = 0; i < P.x.size(); ++i)
        if (P.role[i] >= 0) {
            P.role[i] = static_cast<std::int32_t>(P.rows.size());
            P.rows.push_back(i);
        }
    std::vector<std::uint32_t> ids(P.x.size());
    for (std::uint32_t i = 0; i < ids.size(); ++i) ids[i] = i;
    P.nl.build(P.x, ids, re, 1);
    P.pairs.build(P.x, P.nl, ids, re, 1);
    return P;
}
}  // namespace

class PpeSolve : public ::testing::TestWithParam<std::string> {};

TEST_P(PpeSolve, RecoversKnownSolution) {
    const double l0 = 0.01, re = 3.1 * l0;
    const auto k = lattice_constants(l0, re);
    Patch P = make_patch(30, 30, l0, re);
    PpeSettings s;
    s.preconditioner = GetParam();
    s.tolerance = 1e-12;
    s.warm_start = false;
    PressurePoisson ppe(s);
    const double coef = 2.0 * kDim / (k.lambda * k.n0);
    // First call only assembles A (b = 0 gives p = 0); then b = A p_true.
    std::vector<double> p(P.x.size(), 0.0);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(P.rows.size());
    ppe.solve(P.x, P.pairs, P.rows, P.role, b, coef, re, 0.0, p, 1);
    Eigen::VectorXd truth(P.rows.size());
    for (std::size_t r = 0; r < P.rows.size(); ++r) {
        const Vec& x = P.x[P.rows[r]];
        truth[r] = 1000.0 * std::sin(7 * x.x()) * std::cos(5 * x.y()) + 500.0;
    }
    b = ppe.matrix() * truth;
    const PpeStats st = ppe.solve(P.x, P.pairs, P.rows, P.role, b, coef, re, 0.0, p, 1);
    EXPECT_TRUE(st.converged);
    EXPECT_GT(st.iterations, 0);
    double err = 0;
    for (std::size_t r = 0; r < P.rows.size(); ++r)
        err = std::max(err, std::abs(p[P.rows[r]] - truth[r]));
    EXPECT_LT(err, 1e-6 * 1500.0);
    // The matrix is symmetric with a positive diagonal.
    const Eigen::SparseMatrix<double> A = ppe.matrix();
    EXPECT_LT((A - Eigen::SparseMatrix<double>(A.transpose())).norm(), 1e-9 * A.norm());
    for (int r = 0; r < A.rows(); ++r) EXPECT_GT(A.coeff(r, r), 0.0);
    // Dirichlet particles carry p = 0.
    for (std::size_t i = 0; i < P.x.size(); ++i) {
        if (P.role[i] < 0) {
            EXPECT_EQ(p[i], 0.0);
        }
    }
}

// The assembled matrix itself, against the analytic Laplacian: A p = -<lap p> (A_ij = -a_ij,
// A_ii = sum a_ij), and on the lattice the MPS Laplacian with lambda from the lattice is exact
// for f = |x|^2 (lap f = 2d = 4; the linear part cancels by symmetry) at rows whose
// neighbourhood is whole: their neighbours within re all unknowns, none Dirichlet. So A f = -4
// there, with p = 0 at the Dirichlet neighbours of other rows counting as f's values missing.
TEST(PpeAssembly, MatrixTimesAQuadraticIsMinusItsLaplacian) {
    const double l0 = 0.01, re = 3.1 * l0;
    const auto k = lattice_constants(l0, re);
    Patch P = make_patch(30, 30, l0, re);
    PressurePoisson ppe(PpeSettings{});
    const double coef = 2.0 * kDim / (k.lambda * k.n0);
    std::vector<double> p(P.x.size(), 0.0);
    const Eigen::VectorXd b = Eigen::VectorXd::Zero(P.rows.size());
    ppe.solve(P.x, P.pairs, P.rows, P.role, b, coef, re, 0.0, p, 1);
    Eigen::VectorXd f(P.rows.size());
    for (std::size_t r = 0; r < P.rows.size(); ++r) f[r] = P.x[P.rows[r]].squaredNorm();
    const Eigen::VectorXd Af = ppe.matrix() * f;
    int whole = 0;
    for (std::size_t r = 0; r < P.rows.size(); ++r) {
        const std::uint32_t i = P.rows[r];
        bool inner = true;
        for (std::uint32_t j = 0; j < P.x.size(); ++j)
            if (j != i && (P.x[j] - P.x[i]).norm() < re && P.role[j] < 0) inner = false;
        if (!inner) continue;
        ++whole;
        EXPECT_NEAR(Af[r], -2.0 * kDim, 1e-9) << "row " << r;
    }
    EXPECT_GT(whole, 100);  // 30 x 30 less a ring of 2 and the 3 l0 reach: 20 x 20 rows
    // And with diag_extra (artificial compressibility) only the diagonal moves.
    ppe.solve(P.x, P.pairs, P.rows, P.role, b, coef, re, 5.0, p, 1);
    EXPECT_NEAR((ppe.matrix() * f - Af).norm(), 5.0 * f.norm(), 1e-9 * f.norm());
}

INSTANTIATE_TEST_SUITE_P(Preconditioners, PpeSolve,
                         ::testing::Values("jacobi", "ic", "twolevel"));

// The coarse-grid correction is what makes "twolevel" worth its cost: on a shallow layer under a
// free surface (the flume's case) it must need several times fewer CG iterations than Jacobi
// for the same tolerance, and give the same pressure.
TEST(PpeTwoLevel, FewerIterationsThanJacobiSameSolution) {
    const double l0 = 0.01, re = 3.1 * l0;
    const auto k = lattice_constants(l0, re);
    const double coef = 2.0 * kDim / (k.lambda * k.n0);
    Patch P = make_patch(150, 30, l0, re, false);
    Eigen::VectorXd b(P.rows.size());
    for (std::size_t r = 0; r < P.rows.size(); ++r) b[r] = 1e6;  // uniform source, like gravity
    auto solve = [&](const std::string& pc, std::vector<double>& p) {
        PpeSettings s;
        s.preconditioner = pc;
        s.tolerance = 1e-10;
        s.warm_start = false;
        s.coarse_cell = 3 * l0;
        PressurePoisson ppe(s);
        p.assign(P.x.size(), 0.0);
        return ppe.solve(P.x, P.pairs, P.rows, P.role, b, coef, re, 0.0, p, 1);
    };
    std::vector<double> pj, pt;
    const PpeStats sj = solve("jacobi", pj), st = solve("twolevel", pt);
    EXPECT_TRUE(sj.converged);
    EXPECT_TRUE(st.converged);
    EXPECT_GT(st.coarse_unknowns, 400);  // 150 x 28 rows in cells of 3 l0: 50 x 10 aggregates
    EXPECT_LT(st.iterations * 3, sj.iterations) << st.iterations << " vs " << sj.iterations;
    double diff = 0, scale = 0;
    for (std::size_t i = 0; i < pj.size(); ++i) {
        diff = std::max(diff, std::abs(pj[i] - pt[i]));
        scale = std::max(scale, std::abs(pj[i]));
    }
    EXPECT_LT(diff, 1e-7 * scale);
}

// ppe.coarse_refresh: between refreshes the last coarse matrix is kept and the rows are mapped
// onto its cells. After the layer moved by 0.4 l0 (a row in ~13 % of the cells changes cell) the
// kept matrix must still give the pressure of a fresh setup to the tolerance, with at most a
// few more iterations; moved by half the layer's length (half the rows outside the old cells)
// it must be formed anew instead.
TEST(PpeTwoLevel, KeptCoarseMatrixGivesTheSamePressure) {
    const double l0 = 0.01, re = 3.1 * l0;
    const auto k = lattice_constants(l0, re);
    const double coef = 2.0 * kDim / (k.lambda * k.n0);
    auto settings = [&](int refresh) {
        PpeSettings s;
        s.tolerance = 1e-10;
        s.warm_start = false;
        s.coarse_cell = 3 * l0;
        s.coarse_refresh = refresh;
        return s;
    };
    Patch P0 = make_patch(150, 30, l0, re, false);
    Patch P1 = make_patch(150, 30, l0, re, false, Vec(0.4 * l0, 0.0));
    Patch P2 = make_patch(150, 30, l0, re, false, Vec(75 * l0, 0.0));
    auto solve = [&](PressurePoisson& ppe, Patch& P, std::vector<double>& p) {
        Eigen::VectorXd b(P.rows.size());
        for (std::size_t r = 0; r < P.rows.size(); ++r) b[r] = 1e6;
        p.assign(P.x.size(), 0.0);
        return ppe.solve(P.x, P.pairs, P.rows, P.role, b, coef, re, 0.0, p, 1);
    };
    PressurePoisson kept(settings(4)), fresh(settings(1));
    std::vector<double> p0, p1, p2, q1, q2;
    const PpeStats s0 = solve(kept, P0, p0);
    EXPECT_TRUE(s0.coarse_factorised);
    const PpeStats s1 = solve(kept, P1, p1);  // second solve of four: the kept matrix
    EXPECT_FALSE(s1.coarse_factorised);
    EXPECT_TRUE(s1.converged);
    const PpeStats f1 = solve(fresh, P1, q1);
    EXPECT_TRUE(f1.coarse_factorised);
    EXPECT_LE(s1.iterations, f1.iterations + f1.iterations / 2 + 2)
        << s1.iterations << " vs " << f1.iterations;
    double diff = 0, scale = 0;
    for (std::size_t i = 0; i < p1.size(); ++i) {
        diff = std::max(diff, std::abs(p1[i] - q1[i]));
        scale = std::max(scale, std::abs(q1[i]));
    }
    EXPECT_LT(diff, 1e-7 * scale);
    const PpeStats s2 = solve(kept, P2, p2);  // third solve, but most rows off the old cells
    EXPECT_TRUE(s2.coarse_factorised);
    EXPECT_TRUE(s2.converged);
    const PpeStats f2 = solve(fresh, P2, q2);
    EXPECT_EQ(s2.iterations, f2.iterations);
}

// The CG and the coarse product run in one parallel team from 1,000 rows on. The CG sums its
// dot products block by block, so two or three threads must give the one-thread pressure bit
// for bit. With a Laplacian radius of 6 l0 and a coarse cell of one l0, a coarse column has more
// entries than its slot (~57 > 32), which takes the column-by-column path; it must give the
// same pressure too (bit for bit across threads, to the tolerance against the 3 l0 cells). The
// team is not formed under OMP_WAIT_POLICY=PASSIVE (which the test command sets), so the test
// lifts the policy while it runs.
class PpeThreads : public ::testing::TestWithParam<std::string> {};

TEST_P(PpeThreads, AnyThreadCountGivesTheOneThreadPressureBitForBit) {
    const surge::test::ActiveWaitPolicy active;
    const double l0 = 0.01;
    for (const double re : {3.1 * l0, 6.0 * l0}) {
        const auto k = lattice_constants(l0, re);
        const double coef = 2.0 * kDim / (k.lambda * k.n0);
        Patch P = make_patch(120, 30, l0, re, false);
        ASSERT_GT(P.rows.size(), 1000u);
        Eigen::VectorXd b(P.rows.size());
        for (std::size_t r = 0; r < P.rows.size(); ++r)
            b[r] = 1e6 * (1.0 + 0.3 * std::sin(0.05 * static_cast<double>(r)));
        auto solve = [&](int threads, double cell, std::vector<double>& p) {
            PpeSettings s;
            s.preconditioner = GetParam();
            s.tolerance = 1e-10;
            s.warm_start = false;
            s.coarse_cell = cell;
            PressurePoisson ppe(s);
            p.assign(P.x.size(), 0.0);
            return ppe.solve(P.x, P.pairs, P.rows, P.role, b, coef, re, 0.0, p, threads);
        };
        // The solver's own split: two parts (the mobile rows, then the walls'), each in shares
        // that are no whole blocks, so that every thread owns two stretches of rows.
        auto solve_split = [&](int threads, std::vector<double>& p) {
            PpeSettings s;
            s.preconditioner = GetParam();
            s.tolerance = 1e-10;
            s.warm_start = false;
            s.coarse_cell = 3 * l0;
            PressurePoisson ppe(s);
            p.assign(P.x.size(), 0.0);
            const auto n = static_cast<std::ptrdiff_t>(P.rows.size());
            return ppe.solve(P.x, P.pairs, P.rows, P.role, b, coef, re, 0.0, p,
                             ThreadSplit::parts({n / 3 + 5, n - n / 3 - 5}, threads));
        };
        std::vector<double> p1, p2, p3, p_fine1, p_fine2, p_split2, p_split3;
        const PpeStats s1 = solve(1, 3 * l0, p1);
        EXPECT_EQ(solve_split(2, p_split2).team, 2);
        EXPECT_EQ(solve_split(3, p_split3).team, 3);
        EXPECT_EQ(p_split2, p1) << "re = " << re / l0 << " l0";
        EXPECT_EQ(p_split3, p1) << "re = " << re / l0 << " l0";
        const PpeStats s2 = solve(2, 3 * l0, p2);
        const PpeStats s3 = solve(3, 3 * l0, p3);
        const PpeStats sf = solve(1, 1.0 * l0, p_fine1);
        solve(2, 1.0 * l0, p_fine2);
        EXPECT_TRUE(s1.converged);
        EXPECT_TRUE(sf.converged);
        // The teams did form: the comparison is of one thread against two and three.
        EXPECT_EQ(s1.team, 1);
        EXPECT_EQ(s2.team, 2);
        EXPECT_EQ(s3.team, 3);
        EXPECT_EQ(s2.iterations, s1.iterations);
        EXPECT_EQ(s3.iterations, s1.iterations);
        EXPECT_EQ(p2, p1) << "re = " << re / l0 << " l0";
        EXPECT_EQ(p3, p1) << "re = " << re / l0 << " l0";
        EXPECT_EQ(p_fine2, p_fine1) << "re = " << re / l0 << " l0";
        double dfine = 0, scale = 0;
        for (std::size_t i = 0; i < p1.size(); ++i) {
            dfine = std::max(dfine, std::abs(p1[i] - p_fine1[i]));
            scale = std::max(scale, std::abs(p1[i]));
        }
        EXPECT_GT(scale, 0.0);
        EXPECT_LT(dfine, 1e-7 * scale) << "re = " << re / l0 << " l0";
    }
}

INSTANTIATE_TEST_SUITE_P(Preconditioners, PpeThreads, ::testing::Values("jacobi", "twolevel"));

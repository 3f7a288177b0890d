#pragma once
// Pressure Poisson equation of MPS (Koshizuka & Oka 1996, paper Sec. 2.1 eqs. 4-5).
//   <lap p>_i = 2d/(lambda n0) sum_j (p_j - p_i) w_ij = -rhs_i
// written as the symmetric positive (semi-)definite system A p = b with
//   A_ii = sum_j a_ij (+ rho alpha / dt^2),  A_ij = -a_ij,  a_ij = 2d/(lambda n0) w(r_ij, re_lap)
// (with set_density_scale, a_ij also times the pair's mean of rho / rho_i: variable density)
// over the PPE particles (fluid, rigid and wall particles that are not on the free surface).
// Free-surface neighbours are Dirichlet (p = 0): they add to the diagonal only. Dummy particles
// are outside the system. Solved by preconditioned conjugate gradient, warm-started from the
// previous pressure: Jacobi or the two-level preconditioner (sim/ppe_twolevel.hpp) in the
// project's own fused CG loop, or Eigen's CG with incomplete Cholesky. Units: p [Pa], b [Pa/m^2].
#include <Eigen/Sparse>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/neighbor_grid.hpp"
#include "sim/particles.hpp"
#include "sim/ppe_twolevel.hpp"

namespace surge::sim {

struct PpeSettings {
    std::string preconditioner = "twolevel";  // "jacobi", "ic" or "twolevel"
    double coarse_cell = 0.021;             // aggregate side of "twolevel" [m]
    int coarse_refresh = 4;                 // "twolevel": solves per coarse factorisation
    double tolerance = 1e-6;                // relative residual
    int max_iterations = 2000;
    bool warm_start = true;
};

struct PpeStats {
    int unknowns = 0;
    long nonzeros = 0;
    int iterations = 0;
    double residual = 0;  // relative, as Eigen reports it
    bool converged = true;
    int coarse_unknowns = 0;  // "twolevel": aggregates in the coarse system (0: fell back)
    bool coarse_analysed = false;    // "twolevel": the coarse pattern changed, analysed anew
    bool coarse_factorised = false;  // "twolevel": the coarse matrix formed and factorised
    int team = 1;  // threads the CG ran with (one below 1,000 rows or under a passive wait)
};

// Role of a particle in the PPE: its row, or one of these.
inline constexpr std::int32_t kPpeOutside = -2;    // dummy, inactive, open gate
inline constexpr std::int32_t kPpeDirichlet = -1;  // free surface: p = 0

class PressurePoisson {
public:
    explicit PressurePoisson(PpeSettings s) : s_(std::move(s)) {}

    // pairs: each particle's neighbours within at least re with their distance (weights are
    // taken from it when its radius is re). rows[k] = particle of row k; role[i] = row of particle
    // i or kPpe*. b has one entry per row. diag_extra is added to every diagonal (artificial
    // compressibility). On return p holds the new pressure for rows; the other entries are the
    // caller's (the Solver zeroes them). split: which thread assembles and solves which rows
    // (thread_split.hpp; its team is the threads asked for), so that each row stays in one core's
    // cache through the step. With a thread count, the rows in equal shares.
    PpeStats solve(const std::vector<Vec>& x, const PairList& pairs,
                   const std::vector<std::uint32_t>& rows, const std::vector<std::int32_t>& role,
                   const Eigen::VectorXd& b, double lap_coef, double re, double diag_extra,
                   std::vector<double>& p, const ThreadSplit& split);
    PpeStats solve(const std::vector<Vec>& x, const PairList& pairs,
                   const std::vector<std::uint32_t>& rows, const std::vector<std::int32_t>& role,
                   const Eigen::VectorXd& b, double lap_coef, double re, double diag_extra,
                   std::vector<double>& p, int threads) {
        return solve(x, pairs, rows, role, b, lap_coef, re, diag_extra, p,
                     ThreadSplit::even(static_cast<std::ptrdiff_t>(rows.size()), threads));
    }

    const Eigen::SparseMatrix<double, Eigen::RowMajor>& matrix() const { return A_; }

    // Variable density (mps.ppe_density = particle): scale[i] = rho_ref / rho_i for every
    // particle, and each coupling a_ij is multiplied by (scale[i] + scale[j]) / 2, so the
    // system is div(rho_ref / rho grad p) = b and stays symmetric. nullptr (the default): every
    // particle as the reference density. The vector must outlive the solves.
    void set_density_scale(const std::vector<double>* scale) { scale_ = scale; }

private:
    // team: the threads of its parallel region (1: serial); split: the rows of each thread,
    // its cuts on block boundaries.
    void pcg(const Eigen::VectorXd& b, bool twolevel, int team, const ThreadSplit& split,
             PpeStats& st);
    ThreadSplit block_split_;  // the solve's split, cut at the nearest block boundaries

    PpeSettings s_;
    const std::vector<double>* scale_ = nullptr;
    Eigen::SparseMatrix<double, Eigen::RowMajor> A_;
    std::vector<std::int32_t> row_nnz_;
    Eigen::VectorXd x0_, sol_;
    Eigen::VectorXd diag_, inv_diag_, r_, z_, q_, d_;  // CG work vectors, kept between steps
    // Rows per block of the CG's dot products: each block's partial sums are taken on their
    // own and the blocks' added in order, so the sums do not depend on the thread count.
    static constexpr std::ptrdiff_t kBlock = 64;
    // The blocks' partial sums, slot by slot (a slot per dot product): each total then reads
    // few cache lines from the other cores (a line per block made it ~nb lines per total).
    std::vector<double> part_;
    std::vector<Vec> pos_;
    TwoLevelPreconditioner two_level_;
    long solves_ = 0;  // solves so far (the coarse refresh counts them)
};

}  // namespace surge::sim

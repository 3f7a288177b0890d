#pragma once
// Two-level preconditioner for the PPE conjugate gradient (ppe.preconditioner = "twolevel").
//
// Jacobi-preconditioned CG needs ~100 iterations per step on the MPS Laplacian, because the
// smooth part of the error (wavelengths of the flow depth) is reduced only a little per
// iteration. This preconditioner adds a coarse-grid correction that removes that part directly:
// the PPE rows are grouped into aggregates (all particles in a square cell of side
// coarse_cell), the coarse matrix is Ac = P^T A P with P the piecewise-constant prolongation
// (row i -> its aggregate), and Ac is factorised with Eigen's sparse LDL^T in the natural
// order (the aggregates are numbered so that Ac is a narrow band: ppe_twolevel.cpp). The
// preconditioner is the additive (symmetric, so CG stays valid) combination
//     M^-1 r = D^-1 r + P Ac^-1 P^T r.
// Ac is formed and factorised every ppe.coarse_refresh-th step only; between, each row takes
// the correction of the cell it lies in now, with the last Ac (rows in cells that held none
// then get the Jacobi part alone). A preconditioner only steers CG, which still stops at the
// same residual: on the dam break a refresh every 4 steps costs 5 % more iterations and saves
// 13 % of the PPE time (2026-12-24).
// Measured on the dam break (a/32, 1 thread): 106 Jacobi iterations per step -> 25; the
// multiplicative two-grid cycle (Jacobi smoothing around the coarse correction) took 13
// iterations but two extra matrix products each, and was 9 % slower overall.
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <cstdint>
#include <vector>

#include "sim/vec.hpp"

namespace surge::sim {

class TwoLevelPreconditioner {
public:
    using Mat = Eigen::SparseMatrix<double, Eigen::RowMajor>;

    // pos[k] is the position of row k's particle, cell the aggregate side [m]. Returns false
    // when the coarse matrix cannot be factorised (a part of the fluid with no free surface
    // makes A singular); the caller then falls back to Jacobi.
    // threads: OpenMP threads for the coarse product (the caller decides; 1 is serial).
    // reuse: keep the last factorised Ac if the rows still map onto its cells (see above).
    bool setup(const Mat& A, const std::vector<Vec>& pos, double cell, int threads = 1,
               bool reuse = false);
    // z = M^-1 r = D^-1 r + P Ac^-1 P^T r in two parts: coarse_correction(r) solves the coarse
    // system for r (called by every thread of the enclosing OpenMP team, or by one thread
    // outside a parallel region: the restriction is shared out by aggregate, the coarse solve
    // runs on one thread, and the threads meet at a barrier after it); then the caller forms
    // z_i = r_i / A_ii + correction(i) for any row, on any thread.
    void coarse_correction(const Eigen::VectorXd& r) const;
    double correction(std::ptrdiff_t i) const { return ec_[agg_[i]]; }
    int coarse_size() const { return nc_; }
    long analyses() const { return analyses_; }  // symbolic analyses of Ac so far
    long reuses() const { return reuses_; }      // setups that kept the last Ac

private:
    bool map_to_last(const std::vector<Vec>& pos, double cell);
    void group_rows(std::int32_t n);

    int nc_ = 0;
    std::vector<std::int32_t> agg_;        // row -> aggregate
    std::vector<std::int32_t> agg_start_;  // rows of aggregate I: agg_rows_[agg_start_[I] ..]
    std::vector<std::int32_t> agg_rows_;
    std::vector<std::int32_t> fill_;  // group_rows' scratch
    Eigen::SparseMatrix<double> Ac_;
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower,
                          Eigen::NaturalOrdering<int>>
        ldlt_;
    mutable Eigen::VectorXd rc_, ec_;
    std::vector<std::int64_t> key_;      // row -> cell
    std::vector<std::int32_t> cell_id_;  // dense cell table -> aggregate
    std::vector<int> pattern_outer_, pattern_inner_;  // Ac pattern of the last analysis
    struct Scratch {  // one thread's scratch of the coarse product, kept between steps
        std::vector<double> acc;
        std::vector<char> seen;
        std::vector<std::int32_t> touched;
    };
    static constexpr int kSlot = 32;  // room per coarse column (3 l0 cells couple to <= 13)
    std::vector<Scratch> scratch_;
    std::vector<int> col_count_;
    std::vector<std::int32_t> col_j_;
    std::vector<double> col_v_;
    bool analysed_ = false;
    long analyses_ = 0;
    // The frame of the last factorised Ac (for reuse): cell origin, extent and numbering.
    bool reusable_ = false;
    std::int64_t fcx0_ = 0, fcy0_ = 0, fnx_ = 0, fny_ = 0;
    bool falong_x_ = true;
    double fcell_ = 0;
    long reuses_ = 0;
};

}  // namespace surge::sim

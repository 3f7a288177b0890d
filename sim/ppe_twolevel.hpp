#pragma once
// Two-level preconditioner for the PPE conjugate gradient (ppe.preconditioner = "twolevel").
//
// Jacobi-preconditioned CG needs ~100 iterations per step on the MPS Laplacian, because the
// smooth part of the error (wavelengths of the flow depth) is reduced only a little per
// iteration. This preconditioner adds a coarse-grid correction that removes that part directly:
// the PPE rows are grouped into aggregates (all particles in a square cell of side
// coarse_cell), the coarse matrix is Ac = P^T A P with P the piecewise-constant prolongation
// (row i -> its aggregate), and Ac is factorised with Eigen's sparse LDL^T. One application is
// a symmetric two-grid cycle, so CG stays valid:
//     z1 = w D^-1 r                    (damped Jacobi, pre-smoothing)
//     z2 = z1 + P Ac^-1 P^T (r - A z1)  (coarse correction)
//     z  = z2 + w D^-1 (r - A z2)      (damped Jacobi, post-smoothing)
// Measured in docs/validation.md ("PPE solver"): iterations and wall time per solve against
// Jacobi and incomplete Cholesky.
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <cstdint>
#include <vector>

#include "sim/vec.hpp"

namespace surge::sim {

class TwoLevelPreconditioner {
public:
    using Mat = Eigen::SparseMatrix<double, Eigen::RowMajor>;

    // diag is A's diagonal; pos[k] the position of row k's particle; cell the aggregate side [m]. Returns false when
    // the coarse matrix cannot be factorised (a part of the fluid with no free surface makes A
    // singular); the caller then falls back to Jacobi.
    bool setup(const Mat& A, const Eigen::VectorXd& diag, const std::vector<Vec>& pos,
               double cell, int threads);
    // z = M^-1 r. z must not alias r.
    void apply(const Eigen::VectorXd& r, Eigen::VectorXd& z) const;
    int coarse_size() const { return nc_; }

private:
    void residual(const Eigen::VectorXd& r, const Eigen::VectorXd& z, Eigen::VectorXd& out) const;

    const Mat* A_ = nullptr;
    int threads_ = 1;
    int nc_ = 0;
    double omega_ = 2.0 / 3.0;  // Jacobi damping: the smoother contracts for any SPD M-matrix
    Eigen::VectorXd inv_diag_;
    std::vector<std::int32_t> agg_;        // row -> aggregate
    std::vector<std::int32_t> agg_start_;  // rows of aggregate I: agg_rows_[agg_start_[I] ..]
    std::vector<std::int32_t> agg_rows_;
    Eigen::SparseMatrix<double> Ac_;
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> ldlt_;
    mutable Eigen::VectorXd t_, rc_, ec_;
};

}  // namespace surge::sim

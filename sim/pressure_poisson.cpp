#include "sim/pressure_poisson.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <algorithm>
#include <cmath>

#ifdef _OPENMP
#include <omp.h>
#else
inline int omp_get_thread_num() { return 0; }
inline int omp_get_num_threads() { return 1; }
#endif

#include "sim/mps_kernel.hpp"

namespace surge::sim {

namespace {
// Deterministic parallel sum: each thread sums a fixed contiguous block, the blocks are added
// in order, so the result is identical from run to run for a fixed thread count.
template <class F>
double block_sum(std::ptrdiff_t n, int threads, F&& term) {
    if (threads <= 1 || n < 4000) {
        double s = 0;
        for (std::ptrdiff_t i = 0; i < n; ++i) s += term(i);
        return s;
    }
    double part[64] = {};
    const int T = std::min(threads, 64);
#pragma omp parallel num_threads(T)
    {
        const int t = omp_get_thread_num(), nt = omp_get_num_threads();
        const std::ptrdiff_t lo = n * t / nt, hi = n * (t + 1) / nt;
        double s = 0;
        for (std::ptrdiff_t i = lo; i < hi; ++i) s += term(i);
        part[t] = s;
    }
    double s = 0;
    for (int t = 0; t < T; ++t) s += part[t];
    return s;
}
}  // namespace

// Preconditioned conjugate gradient on A_ sol_ = b, from the guess in sol_. The vector updates
// are fused with the products and dot products they feed (one pass each).
void PressurePoisson::pcg(const Eigen::VectorXd& b, bool twolevel, int threads, PpeStats& st) {
    const auto n = static_cast<std::ptrdiff_t>(b.size());
    const auto* outer = A_.outerIndexPtr();
    const auto* inner = A_.innerIndexPtr();
    const auto* val = A_.valuePtr();
    auto row_dot = [&](std::ptrdiff_t i, const Eigen::VectorXd& v) {
        double s = 0;
        for (auto q = outer[i]; q < outer[i + 1]; ++q) s += val[q] * v[inner[q]];
        return s;
    };
    inv_diag_ = diag_.cwiseInverse();
    r_.resize(n);
    z_.resize(n);
    q_.resize(n);
    const double bnorm2 = block_sum(n, threads, [&](std::ptrdiff_t i) { return b[i] * b[i]; });
    if (bnorm2 == 0.0) {
        sol_.setZero();
        st.residual = 0;
        return;
    }
    const double thr2 = s_.tolerance * s_.tolerance * bnorm2;
    double rr = block_sum(n, threads, [&](std::ptrdiff_t i) {
        r_[i] = b[i] - row_dot(i, sol_);
        return r_[i] * r_[i];
    });
    auto precondition = [&]() {  // z = M^-1 r, returns r.z
        if (twolevel) {
            two_level_.apply(r_, z_);
            return block_sum(n, threads, [&](std::ptrdiff_t i) { return r_[i] * z_[i]; });
        }
        return block_sum(n, threads, [&](std::ptrdiff_t i) {
            z_[i] = inv_diag_[i] * r_[i];
            return r_[i] * z_[i];
        });
    };
    int it = 0;
    if (rr > thr2) {
        double rz = precondition();
        d_ = z_;
        for (it = 1; it <= s_.max_iterations; ++it) {
            const double dq = block_sum(n, threads, [&](std::ptrdiff_t i) {
                q_[i] = row_dot(i, d_);
                return d_[i] * q_[i];
            });
            const double alpha = rz / dq;
            rr = block_sum(n, threads, [&](std::ptrdiff_t i) {
                sol_[i] += alpha * d_[i];
                r_[i] -= alpha * q_[i];
                return r_[i] * r_[i];
            });
            if (rr <= thr2) break;
            const double rz_new = precondition();
            const double beta = rz_new / rz;
            rz = rz_new;
            for (std::ptrdiff_t i = 0; i < n; ++i) d_[i] = z_[i] + beta * d_[i];
        }
        if (it > s_.max_iterations) {
            it = s_.max_iterations;
            st.converged = false;
        }
    }
    st.iterations = it;
    st.residual = std::sqrt(rr / bnorm2);
}

PpeStats PressurePoisson::solve(const std::vector<Vec>& x, const PairList& pairs,
                                const std::vector<std::uint32_t>& rows,
                                const std::vector<std::int32_t>& role, const Eigen::VectorXd& b,
                                double lap_coef, double re, double diag_extra,
                                std::vector<double>& p, int threads) {
    PpeStats st;
    const auto n = static_cast<std::ptrdiff_t>(rows.size());
    st.unknowns = static_cast<int>(n);
    if (n == 0) return st;
    const bool stored = re == pairs.radius();  // the pair list's weights are w(r, re)

    // Pass 1: non-zeros per row (diagonal + PPE neighbours within re).
    row_nnz_.assign(n, 0);
#pragma omp parallel for schedule(static) num_threads(threads)
    for (std::ptrdiff_t k = 0; k < n; ++k) {
        const std::uint32_t i = rows[k];
        std::int32_t c = 1;
        for (auto q = pairs.begin(i); q < pairs.end(i); ++q)
            if (role[pairs.j(q)] >= 0 && pairs.d(q) < re) ++c;
        row_nnz_[k] = c;
    }
    // The storage is kept between steps; only its size changes with the neighbourhood.
    A_.resize(n, n);
    A_.resizeNonZeros(0);
    auto* outer = A_.outerIndexPtr();
    outer[0] = 0;
    for (std::ptrdiff_t k = 0; k < n; ++k) outer[k + 1] = outer[k] + row_nnz_[k];
    A_.resizeNonZeros(outer[n]);
    st.nonzeros = outer[n];
    auto* inner = A_.innerIndexPtr();
    auto* val = A_.valuePtr();

    // Pass 2: fill. Columns are sorted within each row only for Eigen's incomplete Cholesky,
    // which needs it; the project's own CG and preconditioners take the diagonal from diag_.
    const bool sort_columns = s_.preconditioner == "ic";
    diag_.resize(n);
#pragma omp parallel for schedule(static) num_threads(threads)
    for (std::ptrdiff_t k = 0; k < n; ++k) {
        const std::uint32_t i = rows[k];
        int w = outer[k];
        double diag = diag_extra;
        for (auto q = pairs.begin(i); q < pairs.end(i); ++q) {
            const std::uint32_t j = pairs.j(q);
            if (role[j] == kPpeOutside || pairs.d(q) >= re) continue;
            const double a = lap_coef * (stored ? pairs.w(q) : weight(pairs.d(q), re));
            diag += a;
            if (role[j] >= 0) {
                inner[w] = role[j];
                val[w] = -a;
                ++w;
            }
        }
        inner[w] = static_cast<int>(k);
        val[w] = diag;
        ++w;
        diag_[k] = diag;
        if (!sort_columns) continue;
        // insertion sort of (column, value) pairs: rows are short (~30)
        for (int a = outer[k] + 1; a < w; ++a) {
            const int c = inner[a];
            const double v = val[a];
            int z = a - 1;
            while (z >= outer[k] && inner[z] > c) {
                inner[z + 1] = inner[z];
                val[z + 1] = val[z];
                --z;
            }
            inner[z + 1] = c;
            val[z + 1] = v;
        }
    }

    x0_.resize(n);
    for (std::ptrdiff_t k = 0; k < n; ++k) x0_[k] = s_.warm_start ? p[rows[k]] : 0.0;

    if (s_.preconditioner == "ic") {
        // Eigen's CG with incomplete Cholesky (AMD ordering): fewest iterations, but the
        // factorisation every step costs more than it saves (docs/validation.md).
        Eigen::setNbThreads(threads);
        using Mat = Eigen::SparseMatrix<double, Eigen::RowMajor>;
        Eigen::ConjugateGradient<Mat, Eigen::Lower | Eigen::Upper,
                                 Eigen::IncompleteCholesky<double, Eigen::Lower,
                                                           Eigen::AMDOrdering<int>>>
            cg;
        cg.setTolerance(s_.tolerance);
        cg.setMaxIterations(s_.max_iterations);
        cg.compute(A_);
        sol_ = cg.solveWithGuess(b, x0_);
        st.iterations = static_cast<int>(cg.iterations());
        st.residual = cg.error();
        st.converged = cg.info() == Eigen::Success;
    } else {
        bool twolevel = s_.preconditioner == "twolevel";
        if (twolevel) {
            pos_.resize(n);
            for (std::ptrdiff_t k = 0; k < n; ++k) pos_[k] = x[rows[k]];
            twolevel = two_level_.setup(A_, diag_, pos_, s_.coarse_cell);
            st.coarse_unknowns = twolevel ? two_level_.coarse_size() : 0;
        }
        sol_ = x0_;
        pcg(b, twolevel, threads, st);
    }
    for (std::ptrdiff_t k = 0; k < n; ++k) p[rows[k]] = sol_[k];
    return st;
}

}  // namespace surge::sim

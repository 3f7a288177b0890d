#include "sim/pressure_poisson.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <algorithm>

#include "sim/mps_kernel.hpp"

namespace surge::sim {

PpeStats PressurePoisson::solve(const std::vector<Vec>& x, const NeighborList& nl,
                                const std::vector<std::uint32_t>& rows,
                                const std::vector<std::int32_t>& role, const Eigen::VectorXd& b,
                                double lap_coef, double re, double diag_extra,
                                std::vector<double>& p, int threads) {
    PpeStats st;
    const auto n = static_cast<std::ptrdiff_t>(rows.size());
    st.unknowns = static_cast<int>(n);
    if (n == 0) return st;
    const double re2 = re * re;

    // Pass 1: non-zeros per row (diagonal + PPE neighbours within re).
    row_nnz_.assign(n, 0);
#pragma omp parallel for schedule(static) num_threads(threads)
    for (std::ptrdiff_t k = 0; k < n; ++k) {
        const std::uint32_t i = rows[k];
        std::int32_t c = 1;
        for (auto q = nl.begin(i); q < nl.end(i); ++q) {
            const std::uint32_t j = nl[q];
            if (role[j] >= 0 && (x[j] - x[i]).squaredNorm() < re2) ++c;
        }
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

    // Pass 2: fill, columns sorted within each row (Eigen's factorisations expect that).
#pragma omp parallel for schedule(static) num_threads(threads)
    for (std::ptrdiff_t k = 0; k < n; ++k) {
        const std::uint32_t i = rows[k];
        int w = outer[k];
        double diag = diag_extra;
        for (auto q = nl.begin(i); q < nl.end(i); ++q) {
            const std::uint32_t j = nl[q];
            if (role[j] == kPpeOutside) continue;
            const double r2 = (x[j] - x[i]).squaredNorm();
            if (r2 >= re2) continue;
            const double a = lap_coef * weight(std::sqrt(r2), re);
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

    Eigen::setNbThreads(threads);
    auto run = [&](auto& cg) {
        cg.setTolerance(s_.tolerance);
        cg.setMaxIterations(s_.max_iterations);
        cg.compute(A_);
        sol_ = cg.solveWithGuess(b, x0_);
        st.iterations = static_cast<int>(cg.iterations());
        st.residual = cg.error();
        st.converged = cg.info() == Eigen::Success;
    };
    using Mat = Eigen::SparseMatrix<double, Eigen::RowMajor>;
    if (s_.preconditioner == "ic") {
        Eigen::ConjugateGradient<Mat, Eigen::Lower | Eigen::Upper,
                                 Eigen::IncompleteCholesky<double, Eigen::Lower,
                                                           Eigen::AMDOrdering<int>>>
            cg;
        run(cg);
    } else {
        Eigen::ConjugateGradient<Mat, Eigen::Lower | Eigen::Upper,
                                 Eigen::DiagonalPreconditioner<double>>
            cg;
        run(cg);
    }

    for (std::size_t i = 0; i < p.size(); ++i)
        if (role[i] < 0) p[i] = 0.0;
    for (std::ptrdiff_t k = 0; k < n; ++k) p[rows[k]] = sol_[k];
    return st;
}

}  // namespace surge::sim

#include "sim/pressure_poisson.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "sim/mps_kernel.hpp"

namespace surge::sim {

namespace {
// Under OMP_WAIT_POLICY=PASSIVE a waiting thread sleeps, and each of the CG's ~5 barriers per
// iteration costs a wake-up (microseconds).
bool passive_wait_policy() {
    const char* p = std::getenv("OMP_WAIT_POLICY");
    if (p == nullptr) return false;
    std::string v(p);
    for (auto& c : v) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return v == "passive";
}

// Threads for the CG and the two-level setup: one below 1,000 rows, where the barriers and the
// region would cost more than the rows, and one under the passive wait policy. The result is
// the same with any team (the CG's sums go block by block); only the speed differs. The policy
// is read at each solve (one getenv per step), so a test can change it.
int solver_team(int threads, std::ptrdiff_t rows) {
    return (threads > 1 && rows >= 1000 && !passive_wait_policy()) ? std::min(threads, 64) : 1;
}
}  // namespace

// Preconditioned conjugate gradient on A_ sol_ = b, from the guess in sol_, in one parallel
// region: each thread owns the rows of its segments of `split` (whole blocks of kBlock rows,
// the rows it assembled), and the threads meet at a barrier wherever a dot product or a vector
// that other threads read must be complete. A dot product is summed block by block: each block's
// partial sum over its rows in order, then the blocks' partials in block order, by every thread
// alike. So the iterates do not depend on the number of threads (one thread gives the same bits as
// two), nor on the run. The vector updates are fused with the products and dot products they
// feed.
void PressurePoisson::pcg(const Eigen::VectorXd& b, bool twolevel, int team,
                          const ThreadSplit& split, PpeStats& st) {
    const auto n = static_cast<std::ptrdiff_t>(b.size());
    inv_diag_ = diag_.cwiseInverse();
    r_.resize(n);
    z_.resize(n);
    q_.resize(n);
    d_.resize(n);
    const std::ptrdiff_t nb = (n + kBlock - 1) / kBlock;
    part_.assign(static_cast<std::size_t>(4 * nb), 0.0);
    enum Slot { kB, kRR, kRZ, kDQ };  // one slot per dot product: a barrier always separates
                                      // a slot's reads from its next write
    const double tol2 = s_.tolerance * s_.tolerance;
    const int max_it = s_.max_iterations;
    int iterations = 0;
    double rr_final = 0, bnorm2_final = 0;
#pragma omp parallel num_threads(team) if (team > 1)
    {
        const int t = thread_id(), nt = team_size();
        if (t == 0) st.team = nt;  // the team that formed, not the one asked for
        // This thread's rows: its segments of the split (whole blocks), adjacent ones merged.
        constexpr int kMaxRanges = 8;
        std::ptrdiff_t range_lo[kMaxRanges], range_hi[kMaxRanges];
        int nr = 0;
        bool merged = true;
        split.for_each_range(t, nt, [&](std::ptrdiff_t lo, std::ptrdiff_t hi) {
            if (nr > 0 && range_hi[nr - 1] == lo) {
                range_hi[nr - 1] = hi;
            } else if (nr < kMaxRanges) {
                range_lo[nr] = lo;
                range_hi[nr] = hi;
                ++nr;
            } else {
                merged = false;
            }
        });
        const int* const outer = A_.outerIndexPtr();
        // Local copies: the loops below then keep them in registers.
        const int* const inner = A_.innerIndexPtr();
        const double* const val = A_.valuePtr();
        const double* const bv = b.data();
        const double* const inv_diag = inv_diag_.data();
        double* const x = sol_.data();
        double* const r = r_.data();
        double* const z = z_.data();
        double* const q = q_.data();
        double* const d = d_.data();
        double* const part = part_.data();
        auto row_dot = [outer, inner, val](std::ptrdiff_t i, const double* v) {
            double s = 0;
            for (auto k = outer[i]; k < outer[i + 1]; ++k) s += val[k] * v[inner[k]];
            return s;
        };
        // emit(i, A_i . v) for the rows lo..hi in order, four rows at a time. A row's sum is
        // one chain of dependent additions (each waits for the last); four rows' chains
        // interleaved overlap, and each row still adds its terms in the order of a plain loop,
        // so the result is the same bit for bit.
        auto rows_dot = [outer, inner, val, &row_dot](std::ptrdiff_t lo_, std::ptrdiff_t hi_,
                                                      const double* v, auto&& emit) {
            constexpr int kRows = 4;
            std::ptrdiff_t i = lo_;
            for (; i + kRows <= hi_; i += kRows) {
                int k[kRows], e[kRows];
                double s[kRows];
                int m = outer[i + 1] - outer[i];
                for (int u = 0; u < kRows; ++u) {
                    k[u] = outer[i + u];
                    e[u] = outer[i + u + 1];
                    s[u] = 0;
                    m = std::min(m, e[u] - k[u]);
                }
                for (int c = 0; c < m; ++c)
                    for (int u = 0; u < kRows; ++u) s[u] += val[k[u] + c] * v[inner[k[u] + c]];
                for (int u = 0; u < kRows; ++u) {
                    for (int kk = k[u] + m; kk < e[u]; ++kk) s[u] += val[kk] * v[inner[kk]];
                    emit(i + u, s[u]);
                }
            }
            for (; i < hi_; ++i) emit(i, row_dot(i, v));
        };
        // f(block, first row, end row) for this thread's blocks, in order.
        auto blocks_of = [](std::ptrdiff_t lo, std::ptrdiff_t hi, auto&& f) {
            for (std::ptrdiff_t r0 = lo; r0 < hi; r0 += kBlock)
                f(r0 / kBlock, r0, std::min(r0 + kBlock, hi));
        };
        auto blocks = [&](auto&& f) {
            if (merged) {
                for (int u = 0; u < nr; ++u) blocks_of(range_lo[u], range_hi[u], f);
                return;
            }
            split.for_each_range(
                t, nt, [&](std::ptrdiff_t lo, std::ptrdiff_t hi) { blocks_of(lo, hi, f); });
        };
        // d = z + beta d on this thread's rows, block by block.
        auto update_d = [&](double beta) {
            blocks([&](std::ptrdiff_t, std::ptrdiff_t r0, std::ptrdiff_t r1) {
                for (std::ptrdiff_t i = r0; i < r1; ++i) d[i] = z[i] + beta * d[i];
            });
        };
        auto total = [part, nb](int slot) {
#pragma omp barrier
            double s = 0;
            for (std::ptrdiff_t k = 0; k < nb; ++k) s += part[slot * nb + k];
            return s;
        };
        blocks([&](std::ptrdiff_t k, std::ptrdiff_t r0, std::ptrdiff_t r1) {
            double sb = 0, sr = 0;
            rows_dot(r0, r1, x, [&](std::ptrdiff_t i, double ax) {
                sb += bv[i] * bv[i];
                r[i] = bv[i] - ax;
                sr += r[i] * r[i];
            });
            part[kB * nb + k] = sb;
            part[kRR * nb + k] = sr;
        });
        const double bnorm2 = total(kB);
        double rr = 0;
        for (std::ptrdiff_t k = 0; k < nb; ++k) rr += part[kRR * nb + k];
        const double thr2 = tol2 * bnorm2;
        auto precondition = [&]() {  // z = M^-1 r on this thread's rows; returns r.z overall
            if (twolevel) two_level_.coarse_correction(r_);
            blocks([&](std::ptrdiff_t k, std::ptrdiff_t r0, std::ptrdiff_t r1) {
                double rz = 0;
                for (std::ptrdiff_t i = r0; i < r1; ++i) {
                    z[i] = twolevel ? inv_diag[i] * r[i] + two_level_.correction(i)
                                  : inv_diag[i] * r[i];
                    rz += r[i] * z[i];
                }
                part[kRZ * nb + k] = rz;
            });
            return total(kRZ);
        };
        int it = 0;
        if (bnorm2 != 0.0 && rr > thr2) {
            double rz = precondition();
            blocks([&](std::ptrdiff_t, std::ptrdiff_t r0, std::ptrdiff_t r1) {
                for (std::ptrdiff_t i = r0; i < r1; ++i) d[i] = z[i];
            });
#pragma omp barrier
            for (it = 1; it <= max_it; ++it) {
                blocks([&](std::ptrdiff_t k, std::ptrdiff_t r0, std::ptrdiff_t r1) {
                    double dq = 0;
                    rows_dot(r0, r1, d, [&](std::ptrdiff_t i, double ad) {
                        q[i] = ad;
                        dq += d[i] * ad;
                    });
                    part[kDQ * nb + k] = dq;
                });
                const double alpha = rz / total(kDQ);
                blocks([&](std::ptrdiff_t k, std::ptrdiff_t r0, std::ptrdiff_t r1) {
                    double sr = 0;
                    for (std::ptrdiff_t i = r0; i < r1; ++i) {
                        x[i] += alpha * d[i];
                        r[i] -= alpha * q[i];
                        sr += r[i] * r[i];
                    }
                    part[kRR * nb + k] = sr;
                });
                rr = total(kRR);
                if (rr <= thr2) break;  // every thread has the same rr
                const double rz_new = precondition();
                const double beta = rz_new / rz;
                rz = rz_new;
                update_d(beta);
#pragma omp barrier
            }
        }
        if (t == 0) {
            iterations = it;
            rr_final = rr;
            bnorm2_final = bnorm2;
        }
    }
    if (bnorm2_final == 0.0) {
        sol_.setZero();
        st.residual = 0;
        return;
    }
    st.converged = iterations <= max_it;
    st.iterations = std::min(iterations, max_it);
    st.residual = std::sqrt(rr_final / bnorm2_final);
}

PpeStats PressurePoisson::solve(const std::vector<Vec>& x, const PairList& pairs,
                                const std::vector<std::uint32_t>& rows,
                                const std::vector<std::int32_t>& role, const Eigen::VectorXd& b,
                                double lap_coef, double re, double diag_extra,
                                std::vector<double>& p, const ThreadSplit& split) {
    PpeStats st;
    const auto n = static_cast<std::ptrdiff_t>(rows.size());
    st.unknowns = static_cast<int>(n);
    if (split.size() != n)
        throw std::logic_error("PressurePoisson::solve: the thread split covers " +
                               std::to_string(split.size()) + " rows, not " + std::to_string(n));
    if (n == 0) return st;
    const bool stored = re == pairs.radius();  // the pair list's weights are w(r, re)
    const int threads = split.team;
    // The split's cuts moved to the nearest block boundary (the CG's dot products go block by
    // block); the assembly uses it too, so each thread then solves the rows it assembled.
    block_split_ = split;
    for (std::size_t c = 1; c + 1 < block_split_.cut.size(); ++c)
        block_split_.cut[c] = std::min(n, (block_split_.cut[c] + kBlock / 2) / kBlock * kBlock);
    const ThreadSplit& own = block_split_;

    // Pass 1: non-zeros per row (diagonal + PPE neighbours within re).
    row_nnz_.resize(n);
    for_owned(own, [&](std::ptrdiff_t k) {
        const std::uint32_t i = rows[k];
        std::int32_t c = 1;
        for (auto q = pairs.begin(i); q < pairs.end(i); ++q)
            c += (role[pairs.j(q)] >= 0) & (pairs.d(q) < re);
        row_nnz_[k] = c;
    });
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
    const double* const scale = scale_ != nullptr ? scale_->data() : nullptr;
    diag_.resize(n);
    sol_.resize(n);
    for_owned(own, [&](std::ptrdiff_t k) {
        const std::uint32_t i = rows[k];
        sol_[k] = s_.warm_start ? p[i] : 0.0;  // the CG's first guess
        int w = outer[k];
        double diag = diag_extra;
        // Without a branch per pair (neighbours on the free surface are Dirichlet, in no order
        // a predictor could learn): each pair is written at w, and only an unknown advances w.
        // The row's last slot is the diagonal's, so w never passes it.
        for (auto q = pairs.begin(i); q < pairs.end(i); ++q) {
            const std::int32_t rj = role[pairs.j(q)];
            const bool near = pairs.d(q) < re;
            double a = lap_coef * (stored ? pairs.w(q) : weight(pairs.d(q), re));
            if (scale != nullptr) a *= 0.5 * (scale[i] + scale[pairs.j(q)]);
            diag += (rj != kPpeOutside) & near ? a : 0.0;
            inner[w] = rj;
            val[w] = -a;
            w += (rj >= 0) & near;
        }
        inner[w] = static_cast<int>(k);
        val[w] = diag;
        ++w;
        diag_[k] = diag;
        if (!sort_columns) return;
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
    });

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
        x0_ = sol_;
        sol_ = cg.solveWithGuess(b, x0_);
        st.iterations = static_cast<int>(cg.iterations());
        st.residual = cg.error();
        st.converged = cg.info() == Eigen::Success;
    } else {
        const int team = solver_team(threads, n);
        bool twolevel = s_.preconditioner == "twolevel";
        if (twolevel) {
            pos_.resize(n);
            for (std::ptrdiff_t k = 0; k < n; ++k) pos_[k] = x[rows[k]];
            const long analyses = two_level_.analyses();
            // The coarse matrix is formed and factorised anew every coarse_refresh-th solve;
            // between, the rows are mapped to the last one's cells (ppe_twolevel.hpp).
            const bool reuse = s_.coarse_refresh > 1 && (solves_++ % s_.coarse_refresh) != 0;
            const long reuses = two_level_.reuses();
            twolevel = two_level_.setup(A_, pos_, s_.coarse_cell, team, reuse);
            st.coarse_factorised = twolevel && two_level_.reuses() == reuses;
            st.coarse_unknowns = twolevel ? two_level_.coarse_size() : 0;
            st.coarse_analysed = two_level_.analyses() > analyses;
        }
        pcg(b, twolevel, team, own, st);
    }
    for_owned(own, [&](std::ptrdiff_t k) { p[rows[k]] = sol_[k]; });
    return st;
}

}  // namespace surge::sim

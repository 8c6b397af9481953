#pragma once
// Locally weighted linear regression, Eqs. 10-21, on fixed-size Eigen types: k = 4 (dim S + dim A)
// neighbours is a compile-time constant per task, so a prediction allocates nothing.
//
// Parametrisation: the neighbour inputs enter relative to the query, z_i = [s_i, a_i] − q (with
// periodic axes wrapped, which a fit across ±π needs). That is an affine change of the regressors
// of Eq. 15, so the fit, the residual E (Eq. 18) and the hat-matrix term p_LWR (Eq. 21) are the
// same, and the mean [q, 1] X of Eq. 17 becomes the intercept row of X. It also keeps AᵀA well
// conditioned when the neighbourhood is small. Tikhonov regularisation on the slopes: each of their
// diagonal elements of AᵀA is raised by ridge × itself + 1e-9 × Σw² (scale-free: a column of zeros,
// e.g. an action all neighbours share, gets a zero slope instead of a singular system); the
// intercept is not penalised, so constants are reproduced exactly.
#include <cmath>
#include <cstdint>
#include <cstring>

#include <Eigen/Core>

#include "learner/model.hpp"
#include "learner/transition_store.hpp"

namespace rtdyna::learner {

template <int S, int A>
struct Lwr {
    static constexpr int D = S + A;      // input dimension, Eq. 9
    static constexpr int K = 4 * D;      // neighbours, Eq. 10
    static constexpr int P = D + 1;      // parameters per output (slopes + intercept)
    static constexpr int O = S + 2;      // outputs: Δs, r, t (Eq. 11)
    using RowO = Eigen::Matrix<double, 1, O>;

    struct Fit {
        RowO mean;      // [Δs, r, t] at the query, Eq. 17
        RowO var;       // σ̂², Eq. 19
        double n_lwr;   // Eq. 20
        double p_lwr;   // Eq. 21
    };

    // Four doubles, one neighbour per lane. Passed by reference only: by value its ABI would
    // depend on -march (GCC's -Wpsabi).
    typedef double V4 __attribute__((vector_size(4 * sizeof(double))));
    typedef float F4 __attribute__((vector_size(4 * sizeof(float))));
    static constexpr int G = K / 4;  // vectors per neighbour column

    static double lanes(const V4& v) noexcept { return (v[0] + v[1]) + (v[2] + v[3]); }
    static double sum(const V4 (&a)[G]) noexcept {
        V4 s = a[0];
        #pragma GCC unroll 8
        for (int g = 1; g < G; ++g) s += a[g];
        return lanes(s);
    }
    static double dot(const V4 (&a)[G], const V4 (&b)[G]) noexcept {
        V4 s = a[0] * b[0];
        #pragma GCC unroll 8
        for (int g = 1; g < G; ++g) s += a[g] * b[g];
        return lanes(s);
    }

    // Rows r[0..3] to columns c[0..3] (c[j][l] = r[l][j]) for four-lane vectors of floats or
    // doubles: two rounds of shuffles that stay within 128-bit halves first (unpck) and then
    // swap halves (vperm2f128 for doubles on AVX), eight in all.
    template <class V4T>
    static void transpose4(const V4T (&r)[4], V4T (&c)[4]) noexcept {
        const V4T t0 = __builtin_shufflevector(r[0], r[1], 0, 4, 2, 6), t1 = __builtin_shufflevector(r[0], r[1], 1, 5, 3, 7);
        const V4T t2 = __builtin_shufflevector(r[2], r[3], 0, 4, 2, 6), t3 = __builtin_shufflevector(r[2], r[3], 1, 5, 3, 7);
        c[0] = __builtin_shufflevector(t0, t2, 0, 1, 4, 5);
        c[1] = __builtin_shufflevector(t1, t3, 0, 1, 4, 5);
        c[2] = __builtin_shufflevector(t0, t2, 2, 3, 6, 7);
        c[3] = __builtin_shufflevector(t1, t3, 2, 3, 6, 7);
    }
    // Four rows of up to eight values (lo: the first four, hi: the rest) into lane l of group g
    // of N columns: out[j][g][l] = row l's value j.
    template <int N, class V4T>
    static void columns(const V4T (&lo)[4], const V4T (&hi)[4], V4T (&out)[N][G], int g) noexcept {
        V4T c[4];
        transpose4(lo, c);
        #pragma GCC unroll 4
        for (int j = 0; j < 4 && j < N; ++j) out[j][g] = c[j];
        if constexpr (N > 4) {
            transpose4(hi, c);
            #pragma GCC unroll 4
            for (int j = 4; j < N; ++j) out[j][g] = c[j - 4];
        }
    }

    // exp(x) for x in [-1, 0], four at a time: the weights' exp(-(d/h)²) always has d <= h.
    // e^x = (e^(x/8))^8 with e^(x/8) by its Taylor series to degree 10 (remainder below 10^-17
    // for |x/8| <= 1/8); three squarings multiply the relative error by 8, so the result is within
    // a few units in the last place of std::exp (tests/learner/lwr_test.cpp checks 1e-14). It
    // replaced 24 calls of std::exp per fit, about 1 100 of the two-link update's instructions.
    static void exp_unit(const V4& x, V4& out) noexcept {
        const V4 y = x * 0.125;
        V4 p = y * (1.0 / 3628800.0) + 1.0 / 362880.0;
        p = p * y + 1.0 / 40320.0;
        p = p * y + 1.0 / 5040.0;
        p = p * y + 1.0 / 720.0;
        p = p * y + 1.0 / 120.0;
        p = p * y + 1.0 / 24.0;
        p = p * y + 1.0 / 6.0;
        p = p * y + 0.5;
        p = p * y + 1.0;
        p = p * y + 1.0;
        p = p * p;
        p = p * p;
        out = p * p;
    }

    // Fit on k neighbours (idx, squared distances d2 ascending) of the scaled query q.
    // Any thread; allocation-free.
    //
    // Written as loops over fixed-size arrays rather than Eigen expressions: at these sizes
    // (k <= 28 rows, <= 8 parameters) Eigen sends AᵀA and the LLT solve with several right-hand
    // sides through its blocked GEMM/TRSM kernels, and its element access carries range asserts in
    // this build (no NDEBUG); callgrind showed either costing several times the arithmetic.
    // The per-neighbour work is laid out with one neighbour per vector lane (k = 4 D is a multiple
    // of 4): AᵀA = Σ w_i² x̃_i x̃_iᵀ and AᵀB = Σ w_i² x̃_i y_iᵀ with x̃_i = [z_i, 1] (rows of A are
    // w_i x̃_i, Eq. 15), the residuals and the hat-matrix term then run four neighbours at a time
    // (GCC/Clang vector extensions: AVX2 here, two NEON registers on arm64). Only the P×P Cholesky
    // factorisation and solve stay scalar. Only the result (Fit) is an Eigen row.
    //
    // quadratic_reward (LwrConfig::reward_fit, not the paper's): the reward's mean and σ̂² come from
    // fit_reward_quadratic below instead of Eq. 17-19's linear fit.
    static PredictStatus fit(const float* q, const TransitionStore& store, const uint32_t* idx, const float* d2,
                             const float* period, double ridge, Fit& out, bool quadratic_reward = false) noexcept {
        static_assert(K % 4 == 0, "one neighbour per lane of a 4-wide vector");
        // Eq. 14: nearest-neighbour bandwidth h = max d_i (the last, as d2 is sorted).
        const double h2 = d2[K - 1];
        const double inv_h2 = h2 > 0 ? 1.0 / h2 : 0.0;  // all neighbours at the query: equal weights
        V4 W[G];     // w_i² of the neighbours 4g .. 4g + 3
        V4 Z[D][G];  // z_i: inputs relative to the query (x̃_i without its 1)
        V4 Y[O][G];  // y_i = [Δs, r, t]_i (Eq. 11)
        V4 U[G];     // -(d_i/h)², in [-1, 0] since d2 is ascending
        F4 zf[D][G];  // z_i in single precision, as the inputs are stored
        // Four neighbours at a time: the store pads every row to 8 floats and 8 doubles, so their
        // rows load whole and transpose4 turns them into lanes (a lane at a time, the gather took
        // 1 950 of a cart-double-pole planning step's 25 000 instructions; now about 900).
        static_assert(TransitionStore::kStride == 8 && TransitionStore::kOutStride == 8 && D <= 8 && O <= 8,
                      "rows of two four-lane vectors");
        // Not `(j < 4 ? q_lo : q_hi)[j % 4] = q[j]`: GCC 12.2 with any of UBSan's integer checks
        // (-fsanitize=shift, signed-integer-overflow, integer-divide-by-zero), at -O0 as at -O2,
        // stores a subscript of that conditional lvalue into the wrong lane and drops others
        // (q_hi came out {0, 0, 0, q[6]} for D = 7), so the sanitizer build fitted the wrong query.
        F4 q_lo = {}, q_hi = {};
        #pragma GCC unroll 8
        for (int j = 0; j < D; ++j) {
            if (j < 4) q_lo[j] = q[j];
            else q_hi[j - 4] = q[j];
        }
        #pragma GCC unroll 8
        for (int g = 0; g < G; ++g) {
            F4 d4;
            std::memcpy(&d4, d2 + 4 * g, sizeof d4);
            U[g] = -__builtin_convertvector(d4, V4) * inv_h2;
            F4 lo[4], hi[4] = {};
            V4 y_lo[4], y_hi[4] = {};
            #pragma GCC unroll 4
            for (int l = 0; l < 4; ++l) {
                const float* x = store.input(idx[4 * g + l]);
                std::memcpy(&lo[l], x, sizeof lo[l]);
                lo[l] -= q_lo;
                if constexpr (D > 4) {
                    std::memcpy(&hi[l], x + 4, sizeof hi[l]);
                    hi[l] -= q_hi;
                }
                const double* y = store.output(idx[4 * g + l]);
                std::memcpy(&y_lo[l], y, sizeof y_lo[l]);
                if constexpr (O > 4) std::memcpy(&y_hi[l], y + 4, sizeof y_hi[l]);
            }
            columns(lo, hi, zf, g);
            columns(y_lo, y_hi, Y, g);
        }
        // Periodic axes: the shorter way round, four neighbours at a time (a branch per
        // neighbour and axis cost more than the rest of the gather).
        #pragma GCC unroll 8
        for (int j = 0; j < D; ++j) {
            const float p = period[j];
            #pragma GCC unroll 8
            for (int g = 0; g < G; ++g) {
                F4 z = zf[j][g];
                if (p > 0) {
                    z = z > 0.5f * p ? z - p : z;
                    z = z < -0.5f * p ? z + p : z;
                }
                Z[j][g] = __builtin_convertvector(z, V4);
            }
        }
        // Eq. 13: w = sqrt(exp(-(d/h)^2)), so w² = exp(-(d/h)²)
        #pragma GCC unroll 8
        for (int g = 0; g < G; ++g) exp_unit(U[g], W[g]);
        // Eq. 16: M = AᵀA (lower triangle), C = AᵀB; row and column D belong to the intercept.
        V4 WZ[D][G];
        #pragma GCC unroll 8
        for (int j = 0; j < D; ++j)
            #pragma GCC unroll 8
            for (int g = 0; g < G; ++g) WZ[j][g] = W[g] * Z[j][g];
        double M[P][P];
        double C[P][O];
        #pragma GCC unroll 8
        for (int r = 0; r < D; ++r) {
            #pragma GCC unroll 8
            for (int c = 0; c <= r; ++c) M[r][c] = dot(WZ[r], Z[c]);
            #pragma GCC unroll 8
            for (int o = 0; o < O; ++o) C[r][o] = dot(WZ[r], Y[o]);
        }
        #pragma GCC unroll 8
        for (int c = 0; c < D; ++c) M[D][c] = sum(WZ[c]);
        M[D][D] = sum(W);
        const double n_lwr = M[D][D];  // Eq. 20: Σ w_i², the intercept's diagonal before its ridge
        #pragma GCC unroll 8
        for (int o = 0; o < O; ++o) C[D][o] = dot(W, Y[o]);
        // Tikhonov regularisation, then Cholesky M = L Lᵀ in place (lower triangle).
        // Slopes only: with coinciding neighbours (a plant at rest, a repeated start state) a
        // slope column is collinear with the intercept, and a ridge on both would split each
        // output between them (half the constant, seen from beside the points).
        #pragma GCC unroll 8
        for (int j = 0; j < D; ++j) M[j][j] += ridge * M[j][j] + 1e-9 * M[D][D];
        M[D][D] += 1e-12;
        double inv_l[P];  // 1 / L_jj: the substitutions below multiply instead of dividing
        #pragma GCC unroll 8
        for (int j = 0; j < P; ++j) {
            double d = M[j][j];
            #pragma GCC unroll 8
            for (int c = 0; c < j; ++c) d -= M[j][c] * M[j][c];
            if (!(d > 0)) return PredictStatus::singular_system;
            const double l = std::sqrt(d);
            M[j][j] = l;
            inv_l[j] = 1.0 / l;
            #pragma GCC unroll 8
            for (int r = j + 1; r < P; ++r) {
                double v = M[r][j];
                #pragma GCC unroll 8
                for (int c = 0; c < j; ++c) v -= M[r][c] * M[j][c];
                M[r][j] = v * inv_l[j];
            }
        }
        // X = M⁻¹ C: forward (L u = C) then backward (Lᵀ X = u) substitution, column by column.
        double X[P][O];
        #pragma GCC unroll 8
        for (int o = 0; o < O; ++o) {
            double u[P];
            #pragma GCC unroll 8
            for (int r = 0; r < P; ++r) {
                double v = C[r][o];
                #pragma GCC unroll 8
                for (int c = 0; c < r; ++c) v -= M[r][c] * u[c];
                u[r] = v * inv_l[r];
            }
            #pragma GCC unroll 8
            for (int r = P - 1; r >= 0; --r) {
                double v = u[r];
                #pragma GCC unroll 8
                for (int c = r + 1; c < P; ++c) v -= M[c][r] * X[c][o];
                X[r][o] = v * inv_l[r];
            }
        }
        #pragma GCC unroll 8
        for (int o = 0; o < O; ++o) out.mean(o) = X[D][o];  // Eq. 17 with z = 0 at the query
        // Eq. 18-19: Σ_i E_ij² with E = AX − B, i.e. Σ_i w_i² (x̃_iᵀ X − y_i)².
        // Eq. 21: p = Σ w_i² A_iᵀ (AᵀA)⁻¹ A_i = Σ w_i⁴ |L⁻¹ x̃_i|².
        V4 ssr[O] = {};
        V4 p4 = {};
        for (int g = 0; g < G; ++g) {
            #pragma GCC unroll 8
            for (int o = 0; o < O; ++o) {
                V4 e = X[D][o] - Y[o][g];
                #pragma GCC unroll 8
                for (int r = 0; r < D; ++r) e += Z[r][g] * X[r][o];
                ssr[o] += W[g] * e * e;
            }
            V4 v[P];
            V4 sq = {};
            #pragma GCC unroll 8
            for (int r = 0; r < P; ++r) {
                V4 t = r < D ? Z[r][g] : V4{1.0, 1.0, 1.0, 1.0};
                #pragma GCC unroll 8
                for (int c = 0; c < r; ++c) t -= M[r][c] * v[c];
                v[r] = t * inv_l[r];
                sq += v[r] * v[r];
            }
            p4 += W[g] * W[g] * sq;
        }
        const double p_lwr = lanes(p4);
        out.n_lwr = n_lwr;
        out.p_lwr = p_lwr;
        const double dof = n_lwr - p_lwr;
        if (!(dof > 1e-9)) return PredictStatus::no_residual_dof;
        #pragma GCC unroll 8
        for (int o = 0; o < O; ++o) out.var(o) = lanes(ssr[o]) / dof;  // Eq. 19
        if (quadratic_reward && h2 > 0) {
            const PredictStatus st = fit_reward_quadratic(Z, W, Y[S], 1.0 / std::sqrt(h2), ridge, n_lwr, out.mean(S), out.var(S));
            if (st != PredictStatus::ok) return st;
        }
        if (!out.mean.allFinite() || !out.var.allFinite()) return PredictStatus::non_finite;
        return PredictStatus::ok;
    }

    // The reward refitted on the same neighbours and weights with the squares of the state inputs
    // as extra regressors: [u, u_s², 1] with u = z / h (h of Eq. 14, so that every column is of
    // order one and the ridge means the same for all of them). Why: a reward that peaks at a goal
    // (the two-link's -θ₁² - θ₂² - ...) is concave there, and a line fitted over a neighbourhood
    // lies below the peak by about the curvature times the neighbourhood's spread; the quadratic
    // terms absorb that, so the intercept is the reward at the query without that bias. The same
    // ridge rule as fit(); σ̂² by Eqs. 18-21 with this fit's residuals and hat-matrix term.
    // Any thread; allocation-free.
    static PredictStatus fit_reward_quadratic(const V4 (&Z)[D][G], const V4 (&W)[G], const V4 (&Yr)[G], double inv_h,
                                              double ridge, double n_lwr, double& mean, double& var) noexcept {
        constexpr int Q = D + S + 1;
        V4 X[Q][G];
        #pragma GCC unroll 8
        for (int g = 0; g < G; ++g) {
            #pragma GCC unroll 8
            for (int j = 0; j < D; ++j) X[j][g] = Z[j][g] * inv_h;
            #pragma GCC unroll 8
            for (int j = 0; j < S; ++j) X[D + j][g] = X[j][g] * X[j][g];
            X[Q - 1][g] = V4{1.0, 1.0, 1.0, 1.0};
        }
        double M[Q][Q];
        double b[Q];
        #pragma GCC unroll 16
        for (int r = 0; r < Q; ++r) {
            V4 wx[G];
            #pragma GCC unroll 8
            for (int g = 0; g < G; ++g) wx[g] = W[g] * X[r][g];
            #pragma GCC unroll 16
            for (int c = 0; c <= r; ++c) M[r][c] = dot(wx, X[c]);
            b[r] = dot(wx, Yr);
        }
        const double sw = M[Q - 1][Q - 1];
        #pragma GCC unroll 16
        for (int j = 0; j < Q - 1; ++j) M[j][j] += ridge * M[j][j] + 1e-9 * sw;
        M[Q - 1][Q - 1] += 1e-12;
        double inv_l[Q];
        #pragma GCC unroll 16
        for (int j = 0; j < Q; ++j) {  // Cholesky in place, as in fit() (kept apart: sharing it changed fit()'s rounding)
            double d = M[j][j];
            #pragma GCC unroll 16
            for (int c = 0; c < j; ++c) d -= M[j][c] * M[j][c];
            if (!(d > 0)) return PredictStatus::singular_system;
            const double l = std::sqrt(d);
            M[j][j] = l;
            inv_l[j] = 1.0 / l;
            #pragma GCC unroll 16
            for (int r = j + 1; r < Q; ++r) {
                double v = M[r][j];
                #pragma GCC unroll 16
                for (int c = 0; c < j; ++c) v -= M[r][c] * M[j][c];
                M[r][j] = v * inv_l[j];
            }
        }
        double u[Q], beta[Q];
        #pragma GCC unroll 16
        for (int r = 0; r < Q; ++r) {
            double v = b[r];
            #pragma GCC unroll 16
            for (int c = 0; c < r; ++c) v -= M[r][c] * u[c];
            u[r] = v * inv_l[r];
        }
        #pragma GCC unroll 16
        for (int r = Q - 1; r >= 0; --r) {
            double v = u[r];
            #pragma GCC unroll 16
            for (int c = r + 1; c < Q; ++c) v -= M[c][r] * beta[c];
            beta[r] = v * inv_l[r];
        }
        V4 ssr = {}, p4 = {};
        #pragma GCC unroll 16
        for (int g = 0; g < G; ++g) {
            V4 e = -Yr[g];
            V4 v[Q];
            V4 sq = {};
            #pragma GCC unroll 16
            for (int r = 0; r < Q; ++r) {
                e += X[r][g] * beta[r];
                V4 t = X[r][g];
                #pragma GCC unroll 16
                for (int c = 0; c < r; ++c) t -= M[r][c] * v[c];
                v[r] = t * inv_l[r];
                sq += v[r] * v[r];
            }
            ssr += W[g] * e * e;
            p4 += W[g] * W[g] * sq;
        }
        const double dof = n_lwr - lanes(p4);
        if (!(dof > 1e-9)) return PredictStatus::no_residual_dof;
        mean = beta[Q - 1];
        var = lanes(ssr) / dof;
        return PredictStatus::ok;
    }

    // Turn a fit into a next state, reward and termination (Section III-D readout).
    static void readout(const ModelSpace& sp, const StateVec& s, const Fit& f, Readout mode, rt::Rng& rng,
                        Prediction& out) noexcept {
        for (int j = 0; j < S; ++j) {
            const double sd = std::sqrt(f.var(j));
            out.s_sd[j] = sd;
            double v = s[j] + f.mean(j);
            if (draws_state(mode)) v += sd * rng.normal();
            out.s_next[j] = sp.periodic[j] ? wrap_angle(v) : v;
        }
        for (int j = S; j < kMaxStateDim; ++j) { out.s_next[j] = 0; out.s_sd[j] = 0; }
        out.r_sd = std::sqrt(f.var(S));
        out.r_mean = f.mean(S);
        out.r = out.r_mean + (draws_reward(mode) ? out.r_sd * rng.normal() : 0.0);
        const double pt = f.mean(S + 1) < 0 ? 0.0 : (f.mean(S + 1) > 1 ? 1.0 : f.mean(S + 1));
        out.terminal_p = pt;
        out.terminal = draws_termination(mode) ? (rng.uniform() < pt) : (pt >= 0.5);
    }
};

}  // namespace rtdyna::learner

#include <cmath>

#include "rt/rng.hpp"
#include "rt/ziggurat.hpp"

#include <CppUTest/TestHarness.h>

using rtdyna::rt::Rng;
namespace zig = rtdyna::rt::ziggurat;

TEST_GROUP(Ziggurat){};

TEST(Ziggurat, its_compile_time_exp_log_and_sqrt_agree_with_the_library_ones) {
    for (double x : {-7.0, -3.3, -0.5, -1e-3, 0.0, 0.4, 2.0}) DOUBLES_EQUAL(std::exp(x), zig::detail::exp(x), 1e-14 * std::exp(x));
    for (double y : {1e-6, 0.0025, 0.5, 0.999, 1.0, 1.7, 2.0, 40.0}) DOUBLES_EQUAL(std::log(y), zig::detail::log(y), 1e-15);
    for (double y : {1e-8, 0.3, 1.0, 2.0, 13.35, 1e6}) DOUBLES_EQUAL(std::sqrt(y), zig::detail::sqrt(y), 2e-16 * std::sqrt(y));
    const double r = zig::kTailStart;
    DOUBLES_EQUAL(std::sqrt(M_PI / 2) * std::erfc(r / std::sqrt(2.0)), zig::detail::tail_area(r), 1e-18);
}

TEST(Ziggurat, the_layers_have_equal_areas_and_the_top_one_closes_at_the_peak) {
    const auto& t = zig::kTable;
    CHECK_EQUAL(zig::kTailStart, t.x[1]);
    CHECK_EQUAL(0.0, t.x[zig::kLayers]);
    // The base strip: the box [0, r] under f(r) plus the tail.
    DOUBLES_EQUAL(t.v, zig::kTailStart * std::exp(-0.5 * zig::kTailStart * zig::kTailStart) +
                           std::sqrt(M_PI / 2) * std::erfc(zig::kTailStart / std::sqrt(2.0)), 1e-15);
    for (int i = 1; i < zig::kLayers; ++i) {
        CHECK(t.x[i + 1] < t.x[i]);
        DOUBLES_EQUAL(std::exp(-0.5 * t.x[i] * t.x[i]), t.f[i], 1e-15);
        // Each box's area: its width times its height, v (the top one by the closure at f = 1).
        DOUBLES_EQUAL(t.v, t.x[i] * (t.f[i + 1] - t.f[i]), 1e-9 * t.v);
    }
    // The boxes cover the half-density's area sqrt(π/2) with under 1 % to spare: the share of
    // draws that a box's corner outside the curve sends round again.
    const double efficiency = std::sqrt(M_PI / 2) / (zig::kLayers * t.v);
    CHECK(efficiency > 0.99 && efficiency < 1.0);
}

// Φ(z), the standard normal distribution function.
static double phi(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

TEST(Ziggurat, a_million_draws_follow_the_standard_normal_distribution_function_tails_included) {
    Rng rng(2026);
    constexpr int kBins = 64;  // equal-probability bins of N(0, 1)
    double edge[kBins - 1];
    for (int b = 0; b < kBins - 1; ++b) {  // Φ⁻¹((b + 1) / kBins) by bisection
        const double p = (b + 1.0) / kBins;
        double lo = -10, hi = 10;
        for (int it = 0; it < 100; ++it) (phi(0.5 * (lo + hi)) < p ? lo : hi) = 0.5 * (lo + hi);
        edge[b] = 0.5 * (lo + hi);
    }
    const int n = 1000000;
    int count[kBins] = {};
    int beyond_r = 0, beyond_4 = 0, negative = 0;
    double m2 = 0, m4 = 0;
    for (int i = 0; i < n; ++i) {
        const double z = rng.normal();
        int b = 0;
        while (b < kBins - 1 && z >= edge[b]) ++b;
        ++count[b];
        beyond_r += std::fabs(z) > zig::kTailStart;
        beyond_4 += std::fabs(z) > 4.0;
        negative += z < 0;
        m2 += z * z;
        m4 += z * z * z * z;
    }
    // Pearson's χ² over 64 equal bins, 63 degrees of freedom: its 0.999 quantile is about 103.
    const double expected = static_cast<double>(n) / kBins;
    double chi2 = 0;
    for (int c : count) chi2 += (c - expected) * (c - expected) / expected;
    CHECK_TEXT(chi2 < 103, "chi-square over 64 equal-probability bins");
    DOUBLES_EQUAL(1.0, m2 / n, 0.006);
    DOUBLES_EQUAL(3.0, m4 / n, 0.05);
    DOUBLES_EQUAL(0.5, static_cast<double>(negative) / n, 0.002);
    // The tail (layer 0's draws past r) and the far tail: expected 258 and 63, so ±5 sd.
    const double p_r = 2 * phi(-zig::kTailStart), p_4 = 2 * phi(-4.0);
    DOUBLES_EQUAL(p_r * n, beyond_r, 5 * std::sqrt(p_r * n));
    DOUBLES_EQUAL(p_4 * n, beyond_4, 5 * std::sqrt(p_4 * n));
}

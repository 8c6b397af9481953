#pragma once
// The table of the ziggurat method for standard normal draws (Marsaglia and Tsang, "The Ziggurat
// Method for Generating Random Variables", J. Stat. Softw. 5(8), 2000), built at compile time.
//
// Why: every stochastic LWR readout (Section III-D) draws dim S + 1 normals, and by Box-Muller
// each cost a log, a cos and a sqrt: about 6 % of a planning update's instructions on the
// cart-double-pole and the two-link. With this table a draw is one 64-bit random number, a
// multiply and one well-predicted comparison in about 99 % of cases (Rng::normal).
//
// The half-density f(x) = exp(-x²/2), x ≥ 0, is covered by kLayers horizontal layers of equal
// area v. Layer 0 is the base strip of height f(r) plus the tail beyond r, drawn as a box of
// width x[0] = v / f(r); layer i ≥ 1 is the box of width x[i] between heights f(x[i]) and
// f(x[i + 1]), so x[i + 1] = f⁻¹(f(x[i]) + v / x[i]) and x[kLayers] = 0 at the peak. A draw picks
// a layer and a point u·x[i] in its box: below x[i + 1] it is under the curve for sure; else layer
// 0 draws from the tail and the others test the wedge against f.
//
// The constexpr helpers below exist because std::exp and std::log are not constant expressions in
// every compiler this project builds with (clang's fuzz builds); tests/rt/ziggurat_test.cpp checks
// them and the finished table against <cmath>.
#include <cstdint>

namespace rtdyna::rt::ziggurat {

inline constexpr int kLayers = 256;
// Where the tail starts for 256 layers: the r at which the top layer closes at the peak
// (x[kLayers] = 0). The test checks the closure.
inline constexpr double kTailStart = 3.6541528853610088;

struct Table {
    double x[kLayers + 1];  // layer widths, decreasing; x[kLayers] = 0
    double f[kLayers + 1];  // f(x[i]) = exp(-x[i]²/2)
    double v;               // the area of every layer
};

namespace detail {

constexpr double exp(double x) {  // |x| up to a few hundred: the table's arguments are in [-7, 0]
    int halvings = 0;
    while (x > 0.5 || x < -0.5) { x *= 0.5; ++halvings; }
    double term = 1, sum = 1;
    for (int n = 1; n < 30 && sum + term != sum; ++n) { term *= x / n; sum += term; }
    while (halvings-- > 0) sum *= sum;
    return sum;
}

constexpr double log(double y) {  // y > 0: y = 2^e m with m in [1, 2), log m = 2 atanh((m - 1) / (m + 1))
    int e = 0;
    while (y >= 2) { y *= 0.5; ++e; }
    while (y < 1) { y *= 2; --e; }
    const double t = (y - 1) / (y + 1), t2 = t * t;  // t <= 1/3: the series gains a digit per term
    double term = t, sum = 0;
    for (int n = 1; n < 80 && sum + term / n != sum; n += 2) { sum += term / n; term *= t2; }
    return 2 * sum + e * 0.69314718055994530942;
}

constexpr double sqrt(double y) {
    if (y <= 0) return 0;
    double z = y > 1 ? y : 1;
    for (int i = 0; i < 100; ++i) {  // Newton's steps from above: decreasing until it settles
        const double next = 0.5 * (z + y / z);
        if (!(next < z)) break;
        z = next;
    }
    return z;
}

// ∫_r^∞ exp(-t²/2) dt for r ≥ 2, by the continued fraction of the Mills ratio,
// exp(-r²/2) / (r + 1/(r + 2/(r + 3/(r + ...)))), evaluated from a deep level upwards.
constexpr double tail_area(double r) {
    double d = r;
    for (int n = 200; n >= 1; --n) d = r + n / d;
    return exp(-0.5 * r * r) / d;
}

constexpr Table make_table() {
    Table t{};
    const double r = kTailStart;
    const double fr = exp(-0.5 * r * r);
    t.v = r * fr + tail_area(r);
    t.x[0] = t.v / fr;
    t.x[1] = r;
    for (int i = 1; i < kLayers - 1; ++i) t.x[i + 1] = sqrt(-2 * log(exp(-0.5 * t.x[i] * t.x[i]) + t.v / t.x[i]));
    t.x[kLayers] = 0;
    for (int i = 0; i <= kLayers; ++i) t.f[i] = exp(-0.5 * t.x[i] * t.x[i]);
    return t;
}

}  // namespace detail

inline constexpr Table kTable = detail::make_table();

}  // namespace rtdyna::rt::ziggurat

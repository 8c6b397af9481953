#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "learner/problem.hpp"
#include "learner/tile_coding.hpp"
#include "rt/rng.hpp"

#include <CppUTest/TestHarness.h>

using namespace rtdyna::learner;

namespace {
constexpr double kPi = 3.14159265358979323846;

// The pendulum's Table I row: theta (periodic) width pi/10, thetadot width pi; 3 actions.
Problem pendulum_like() {
    Problem p;
    p.state_dim = 2;
    p.action_count = 3;
    p.state_lo = {-kPi, -30};
    p.state_hi = {kPi, 30};
    p.periodic = {true, false};
    p.tile_width = {kPi / 10, kPi};
    return p;
}

// Cart-double-pole's row: 6 dimensions, none periodic.
Problem cart_double_pole_like() {
    Problem p;
    p.state_dim = 6;
    p.action_count = 3;
    p.tile_width = {2.5, 2.5, kPi / 40, kPi / 4, kPi / 40, kPi / 4};
    return p;
}

std::size_t shared(const Features& a, const Features& b) {
    std::size_t n = 0;
    for (int t = 0; t < kTilings; ++t) n += a.idx[std::size_t(t)] == b.idx[std::size_t(t)];
    return n;
}
}  // namespace

TEST_GROUP(TileCoding){};

TEST(TileCoding, activates_exactly_sixteen_distinct_features) {
    const Problem p = cart_double_pole_like();
    TileCoder tc(p, std::size_t{1} << 22);
    rtdyna::rt::Rng rng(3);
    for (int i = 0; i < 200; ++i) {
        StateVec s{};
        for (int d = 0; d < 6; ++d) s[std::size_t(d)] = rng.uniform(-3, 3);
        Features f;
        tc.features(s, static_cast<int>(rng.below(3)), f);
        std::set<uint32_t> distinct(f.idx.begin(), f.idx.end());
        // One tile per tiling; distinct unless two of them hash to the same slot
        // (probability ~ 16*15/2 / 2^22 per state, so 200 states must all be clean).
        UNSIGNED_LONGS_EQUAL(kTilings, distinct.size());
        for (uint32_t idx : f.idx) CHECK(idx < tc.table_size());
    }
}

TEST(TileCoding, gives_different_features_to_different_actions) {
    TileCoder tc(pendulum_like(), 1 << 20);
    Features f[3];
    tc.features_all({1.0, 2.0}, f);
    for (int a = 0; a < 3; ++a) {
        Features g;
        tc.features({1.0, 2.0}, a, g);
        CHECK(g.idx == f[a].idx);
    }
    UNSIGNED_LONGS_EQUAL(0, shared(f[0], f[1]));
    UNSIGNED_LONGS_EQUAL(0, shared(f[1], f[2]));
}

TEST(TileCoding, generalises_over_a_fraction_of_a_tile_and_not_beyond_one) {
    TileCoder tc(pendulum_like(), 1 << 20);
    Features a, b, c;
    tc.features({0.3, 1.0}, 0, a);
    tc.features({0.3 + kPi / 10 / 4, 1.0}, 0, b);  // a quarter tile away: ~3/4 of the tiles shared
    tc.features({0.3 + kPi / 10 * 1.01, 1.0}, 0, c);  // more than a tile away: none shared
    CHECK(shared(a, b) >= 10 && shared(a, b) <= 14);
    UNSIGNED_LONGS_EQUAL(0, shared(a, c));
}

TEST(TileCoding, wraps_angles_continuously_at_plus_minus_pi) {
    TileCoder tc(pendulum_like(), 1 << 20);
    UNSIGNED_LONGS_EQUAL(20, tc.tiles_per_turn(0));
    UNSIGNED_LONGS_EQUAL(0, tc.tiles_per_turn(1));
    Features below, above, same_turn, just_inside, far;
    tc.features({kPi - 1e-9, 0.5}, 1, below);
    tc.features({-kPi + 1e-9, 0.5}, 1, above);
    tc.features({kPi + 1e-9 - 2 * kPi + 4 * kPi, 0.5}, 1, same_turn);  // an unwrapped angle
    // Across the seam the features change exactly as much as across any other point.
    CHECK(shared(below, above) >= 15);
    CHECK(above.idx == same_turn.idx || shared(above, same_turn) >= 15);
    const double d = kPi / 10 / 4;
    tc.features({kPi - d / 2, 0.5}, 1, below);
    tc.features({-kPi + d / 2, 0.5}, 1, above);
    tc.features({1.0 - d / 2, 0.5}, 1, just_inside);
    tc.features({1.0 + d / 2, 0.5}, 1, far);
    const long seam = long(shared(below, above)), inside = long(shared(just_inside, far));
    CHECK(seam >= 11 && seam <= 13);  // a quarter tile: 4 of 16 tilings change (+-1 for rounding)
    CHECK(std::labs(seam - inside) <= 1);
}

TEST(TileCoding, does_not_wrap_a_non_periodic_dimension) {
    TileCoder tc(pendulum_like(), 1 << 20);
    Features lo, hi;
    tc.features({0.0, -kPi * 3 + 1e-9}, 0, lo);
    tc.features({0.0, kPi * 3 - 1e-9}, 0, hi);
    UNSIGNED_LONGS_EQUAL(0, shared(lo, hi));
}

TEST(TileCoding, maps_the_same_state_action_to_the_same_features_from_two_threads) {
    const Problem p = cart_double_pole_like();
    const TileCoder tc(p, std::size_t{1} << 22);
    std::vector<StateVec> states(2000);
    rtdyna::rt::Rng rng(9);
    for (auto& s : states)
        for (int d = 0; d < 6; ++d) s[std::size_t(d)] = rng.uniform(-2, 2);
    std::vector<Features> f1(states.size()), f2(states.size());
    auto work = [&](std::vector<Features>& out) {
        for (int rep = 0; rep < 5; ++rep)
            for (std::size_t i = 0; i < states.size(); ++i) tc.features(states[i], int(i % 3), out[i]);
    };
    std::thread t1(work, std::ref(f1)), t2(work, std::ref(f2));
    t1.join();
    t2.join();
    for (std::size_t i = 0; i < states.size(); ++i) CHECK(f1[i].idx == f2[i].idx);
}

TEST(TileCoding, all_actions_at_once_give_each_action_the_features_it_gets_alone_in_every_dimension_count) {
    // features_all takes its own, shorter way to the same hashes (tile_coding.cpp); features()
    // is the plain one. Every state dimension count, periodic and not, at random states, across
    // the seam at +-pi, at tile boundaries (q mod 16 = 0 and 15), negative, huge and non-finite;
    // in the portable version and in the best this CPU has (AVX-512's where it has it).
    rtdyna::rt::Rng rng(17);
    for (const TileIsa isa : {TileIsa::best, TileIsa::portable}) {
        for (int dim = 1; dim <= kMaxStateDim; ++dim) {
            Problem p;
            p.state_dim = dim;
            p.action_count = 1 + dim % 3 + (dim == 6 ? 6 : 0);  // 2, 3, 1, 2, 3, 9 actions
            for (int d = 0; d < dim; ++d) {
                p.periodic[std::size_t(d)] = d % 2 == 0;
                p.tile_width[std::size_t(d)] = d % 2 == 0 ? kPi / (4 + 3 * d) : 0.25 + d;
            }
            const TileCoder tc(p, std::size_t{1} << 18, isa);
#if defined(__x86_64__)
            const bool has_avx512 = __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
            CHECK_EQUAL(isa == TileIsa::best && has_avx512, tc.uses_avx512());
#else
            CHECK_FALSE(tc.uses_avx512());
#endif
            std::vector<StateVec> states;
            for (int i = 0; i < 500; ++i) {
                StateVec s{};
                for (int d = 0; d < dim; ++d) s[std::size_t(d)] = rng.uniform(-12, 12);
                states.push_back(s);
            }
            for (double edge : {kPi, -kPi, kPi - 1e-12, -kPi + 1e-12, 0.0, -1e-12, 1e-12, 1e300, -1e300,
                                double(NAN), double(INFINITY), -double(INFINITY)}) {
                StateVec s{};
                s.fill(edge);
                states.push_back(s);
            }
            for (int i = 0; i < 200; ++i) {  // exactly on a quantum's edge, and just below it
                StateVec s{};
                for (int d = 0; d < dim; ++d) {
                    const double tile = d % 2 == 0 ? 2 * kPi / tc.tiles_per_turn(d) : p.tile_width[std::size_t(d)];
                    const double quantum = tile / kTilings;
                    const double n = std::floor(rng.uniform(-40, 40));
                    s[std::size_t(d)] = (d % 2 == 0 ? -kPi : 0.0) + n * quantum - (i % 2) * 1e-12;
                }
                states.push_back(s);
            }
            Features all[kMaxActions];
            for (const StateVec& s : states) {
                tc.features_all(s, all);
                for (int a = 0; a < p.action_count; ++a) {
                    Features one;
                    tc.features(s, a, one);
                    CHECK(one.idx == all[a].idx);
                }
            }
        }
    }
}

TEST(TileCoding, survives_non_finite_and_huge_states) {
    TileCoder tc(pendulum_like(), 1 << 10);
    Features f;
    tc.features({std::nan(""), 1e300}, 2, f);
    for (uint32_t i : f.idx) CHECK(i < 1024u);
    tc.features({INFINITY, -INFINITY}, 0, f);
    for (uint32_t i : f.idx) CHECK(i < 1024u);
}

TEST(TileCoding, rejects_bad_widths_sizes_and_dimensions) {
    Problem p = pendulum_like();
    CHECK_THROWS(std::invalid_argument, TileCoder(p, 1000));
    p.tile_width[1] = 0.0;
    CHECK_THROWS(std::invalid_argument, TileCoder(p, 1024));
    p = pendulum_like();
    p.state_dim = 0;
    CHECK_THROWS(std::invalid_argument, TileCoder(p, 1024));
    p = pendulum_like();
    p.action_count = 0;
    CHECK_THROWS(std::invalid_argument, TileCoder(p, 1024));
}

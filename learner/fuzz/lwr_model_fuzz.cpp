// libFuzzer harness: the LWR model (Section III-D, Eqs. 10-21) on arbitrary experience and queries.
// The promise is checked on whatever the bytes make: a prediction either fails with a named
// PredictStatus or is finite everywhere (mean, reward, standard deviations, termination
// probability), with angles wrapped and standard deviations >= 0; never a NaN handed to a planner.
// Input: [shape][readout][n][n transitions: 1 flag byte + (S + S + 1) int16 coordinates each]
// [queries: 1 action byte + S int16 coordinates each].
// A coordinate is int16 / 8192 of its range (so within ±4 ranges), times 1e150 when the
// transition's flag byte asks for it (overflow in the distances and the normal equations).
// fuzz-links: learner/lwr_model.cpp learner/transition_store.cpp
// fuzz-max-len: 8192
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "learner/lwr_model.hpp"
#include "tests/learner/model_fixtures.hpp"

using namespace rtdyna;
using namespace rtdyna::learner;

namespace {

// The shapes make_lwr_model builds with one action dimension: (1,1), the pendulum's (2,1) with a
// periodic angle, the cart-pole's (4,1) and the cart-double-pole's (6,1); three actions.
Problem problem(int shape) {
    static constexpr int kDims[] = {1, 2, 4, 6};
    const int S = kDims[shape % 4];
    return testing::synthetic_problem(S, S >= 2);
}

struct Bytes {
    const uint8_t* p;
    std::size_t n;
    bool take(std::size_t k) const { return n >= k; }
    uint8_t u8() { const uint8_t v = *p; ++p; --n; return v; }
    double coord(double lo, double hi, double scale) {
        int16_t v;
        std::memcpy(&v, p, 2);
        p += 2;
        n -= 2;
        return (lo + hi) / 2 + v / 8192.0 * (hi - lo) / 2 * scale;
    }
};

bool finite_prediction(const Problem& p, const Prediction& out) {
    if (!std::isfinite(out.r) || !std::isfinite(out.r_mean) || !std::isfinite(out.r_sd) || out.r_sd < 0) return false;
    if (!(out.terminal_p >= -1e9 && out.terminal_p <= 1e9)) return false;  // finite (a linear probability)
    for (int j = 0; j < p.state_dim; ++j) {
        if (!std::isfinite(out.s_next[j]) || !std::isfinite(out.s_sd[j]) || out.s_sd[j] < 0) return false;
        if (p.periodic[j] && (out.s_next[j] < -M_PI || out.s_next[j] > M_PI)) return false;
    }
    return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 2) return 0;
    Bytes in{data, size};
    const Problem p = problem(in.u8());
    const uint8_t mode = in.u8();
    static constexpr Readout kReadouts[] = {Readout::stochastic, Readout::mean, Readout::mean_drawn_termination,
                                            Readout::mean_state};
    const Readout readout = (mode & 64) ? Readout::mean_reward : (mode & 32) ? Readout::drawn_state : kReadouts[mode % 4];
    LwrConfig cfg;
    cfg.capacity = 512;
    cfg.eps = (mode & 4) ? 0.5f : 0.0f;
    cfg.periodic_distance = !(mode & 8);
    cfg.reward_fit = (mode & 16) ? LwrConfig::RewardFit::quadratic : LwrConfig::RewardFit::linear;
    std::string error;
    const std::unique_ptr<Model> model = make_lwr_model(p, cfg, &error);
    if (!model) std::abort();
    const int S = p.state_dim;
    const std::size_t row = 1 + 2 * (2 * S + 1);
    if (!in.take(1)) return 0;
    for (int n = in.u8(); n > 0 && in.take(row); --n) {
        const uint8_t flags = in.u8();
        const double scale = (flags & 0x80) ? 1e150 : 1.0;
        Transition t;
        t.a = flags % 3;
        t.terminal = flags & 0x40;
        for (int j = 0; j < S; ++j) t.s[j] = in.coord(p.state_lo[j], p.state_hi[j], scale);
        for (int j = 0; j < S; ++j) t.s_next[j] = in.coord(p.state_lo[j], p.state_hi[j], scale);
        t.r = in.coord(-1.0, 1.0, scale);
        model->add(t);
        if (flags & 0x20) model->add_start_state(t.s);
    }
    model->publish();
    const std::unique_ptr<ModelReader> reader = model->make_reader();
    reader->refresh();
    rt::Rng rng(7);
    StateVec start{};
    if (reader->random_start_state(rng, start))
        for (int j = 0; j < S; ++j)
            if (!std::isfinite(start[j])) std::abort();
    while (in.take(1 + 2 * S)) {
        const int a = in.u8() % 4;  // 3: out of range, a named failure
        StateVec q{};
        for (int j = 0; j < S; ++j) q[j] = in.coord(p.state_lo[j], p.state_hi[j], 1.0);
        Prediction out;
        const PredictStatus st = reader->predict(q, a, readout, rng, out);
        if (a == 3 && st == PredictStatus::ok) std::abort();
        if (st == PredictStatus::ok && !finite_prediction(p, out)) std::abort();
        if (std::string(to_string(st)).empty()) std::abort();
    }
    return 0;
}

#include "learner/perfect_model.hpp"

#include <cmath>

namespace rtdyna::learner {

class PerfectModel::Reader final : public ModelReader {
public:
    explicit Reader(const PerfectModel& m) : m_(m) {}
    void refresh() noexcept override {
        n_ = m_.published_n_.load(std::memory_order_acquire);
        starts_ = m_.published_starts_.load(std::memory_order_acquire);
    }
    std::size_t size() const noexcept override { return n_; }
    PredictStatus predict(const StateVec& s, int a, Readout, rt::Rng&, Prediction& out) noexcept override {
        if (a < 0 || a >= m_.space_.action_count) return PredictStatus::bad_input;
        for (int j = 0; j < m_.space_.state_dim; ++j)
            if (!std::isfinite(s[j])) return PredictStatus::bad_input;
        const Environment::Step st = m_.env_.step(s, a);
        out.s_next = st.s_next;
        out.r = st.r;
        out.r_mean = st.r;
        out.terminal = st.terminal;
        out.s_sd = StateVec{};
        out.r_sd = 0;
        out.terminal_p = st.terminal ? 1.0 : 0.0;
        return PredictStatus::ok;
    }
    bool random_start_state(rt::Rng& rng, StateVec& s) const noexcept override {
        return m_.store_.draw_start_state(rng, starts_, n_, s);
    }
    bool random_state(rt::Rng& rng, StateVec& s) const noexcept override { return m_.store_.draw_state(rng, n_, s); }

private:
    const PerfectModel& m_;
    std::size_t n_ = 0, starts_ = 0;
};

PerfectModel::PerfectModel(const Problem& p, const Environment& env, std::size_t capacity)
    : env_(env), space_(ModelSpace::from(p)), store_(space_, capacity) {}

std::unique_ptr<ModelReader> PerfectModel::make_reader() { return std::make_unique<Reader>(*this); }

void PerfectModel::publish() {
    published_n_.store(store_.size(), std::memory_order_release);
    published_starts_.store(store_.start_count(), std::memory_order_release);
    publishes_.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace rtdyna::learner

#include "learner/sogp_model.hpp"

#include <cmath>

namespace rtdyna::learner {

namespace {
SogpConfig gp_config(const ModelSpace& sp, SogpConfig gp) {
    gp.input_dim = sp.input_dim();
    gp.output_dim = sp.output_dim();
    for (int j = 0; j < sp.input_dim() && j < SogpConfig::kMaxInputs; ++j) gp.period[j] = sp.period[j];
    return gp;
}
}  // namespace

class SogpModel::Reader final : public ModelReader {
public:
    explicit Reader(SogpModel& m) : m_(m), gp_(gp_config(m.space_, m.working_.config())) {}

    void refresh() noexcept override {
        const std::uint64_t v = m_.version_.load(std::memory_order_acquire);
        if (v == seen_) return;
        std::unique_lock<std::mutex> lock(m_.mu_, std::try_to_lock);
        if (!lock.owns_lock()) return;  // never block: keep the older copy one more step
        gp_ = m_.published_;            // same sizes: no allocation
        n_ = m_.published_rows_;
        starts_ = m_.published_starts_;
        seen_ = m_.version_.load(std::memory_order_relaxed);
    }

    std::size_t size() const noexcept override { return n_; }

    PredictStatus predict(const StateVec& s, int a, Readout readout, rt::Rng& rng, Prediction& out) noexcept override {
        const ModelSpace& sp = m_.space_;
        if (gp_.size() == 0) return PredictStatus::no_model;
        if (a < 0 || a >= sp.action_count) return PredictStatus::bad_input;
        for (int j = 0; j < sp.state_dim; ++j)
            if (!std::isfinite(s[j])) return PredictStatus::bad_input;
        float qf[kMaxModelInputDim];
        sp.input(s, a, qf);
        double q[kMaxModelInputDim];
        for (int j = 0; j < sp.input_dim(); ++j) q[j] = qf[j];
        double mean[kMaxModelOutputDim];
        double var = 0.0;
        gp_.predict(q, mean, &var);
        const double sd = std::sqrt(var + gp_.config().noise_var);
        if (!std::isfinite(sd)) return PredictStatus::non_finite;
        for (int j = 0; j < sp.state_dim; ++j) {
            double v = s[j] + mean[j] + (draws_state(readout) ? sd * rng.normal() : 0.0);
            if (sp.periodic[j]) v = wrap_angle(v);
            out.s_next[j] = v;
            out.s_sd[j] = sd;
            if (!std::isfinite(v)) return PredictStatus::non_finite;
        }
        out.r_mean = mean[sp.state_dim];
        out.r = out.r_mean + (draws_reward(readout) ? sd * rng.normal() : 0.0);
        out.r_sd = sd;
        const double pt = mean[sp.state_dim + 1];
        out.terminal_p = pt;
        out.terminal = draws_termination(readout) ? rng.uniform() < pt : pt >= 0.5;  // linear probability model
        return PredictStatus::ok;
    }

    bool random_start_state(rt::Rng& rng, StateVec& s) const noexcept override {
        return m_.store_.draw_start_state(rng, starts_, n_, s);
    }
    bool random_state(rt::Rng& rng, StateVec& s) const noexcept override { return m_.store_.draw_state(rng, n_, s); }

private:
    SogpModel& m_;
    Sogp gp_;
    std::uint64_t seen_ = 0;
    std::size_t n_ = 0, starts_ = 0;
};

SogpModel::SogpModel(const Problem& p, const SogpModelConfig& cfg)
    : space_(ModelSpace::from(p)),
      store_(space_, cfg.capacity),
      working_(gp_config(space_, cfg.gp)),
      published_(gp_config(space_, cfg.gp)) {}

std::unique_ptr<ModelReader> SogpModel::make_reader() { return std::make_unique<Reader>(*this); }

void SogpModel::add(const Transition& t) noexcept {
    if (store_.append(t) != StoreError::ok) return;  // invalid or full: counted by the store
    const std::size_t i = store_.size() - 1;
    const float* qf = store_.input(i);
    const double* y = store_.output(i);  // [Δs (wrapped), r, t]
    double q[kMaxModelInputDim];
    for (int j = 0; j < space_.input_dim(); ++j) q[j] = qf[j];
    working_.add(q, y);
}

void SogpModel::publish() {
    std::lock_guard<std::mutex> lock(mu_);
    published_ = working_;
    published_rows_ = store_.size();
    published_starts_ = store_.start_count();
    published_n_.store(published_rows_, std::memory_order_relaxed);
    version_.fetch_add(1, std::memory_order_release);
}

}  // namespace rtdyna::learner

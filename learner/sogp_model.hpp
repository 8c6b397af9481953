#pragma once
// The sparse online GP of Section III-E as DYNA's model (Table II's "SOGP model" row), behind
// the same Model interface as LWR: one Sogp over the normalised inputs q = [s, a] (Eq. 9) with the
// outputs [Δs, r, t] sharing its basis.
//
// Outputs are in the task's own units, as the paper ran the SOGP library with its defaults
// (w = 0.1, σ0² = 0.1); the GP's mean does not depend on the output scale, only its variance
// reading does. The predicted standard deviation of every output is sqrt(var + σ0²): it is
// used for the stochastic readout and for the planners' "unreliable" test (σ above a state
// dimension's range), which far from the data (var → 1) ends a planning episode for any
// dimension whose range is below sqrt(1.1).
//
// Threads: one writer (model thread) adds and publishes; each planner's reader keeps its own
// copy of the last published GP, taken in refresh() with try_lock, so a reader never blocks
// (when the writer holds the lock, the reader keeps its older copy for one more step) and no
// GP is freed under a reader. Copies are taken about once a second (each publish), and copying
// into a matrix of the same size does not allocate.
#include <atomic>
#include <memory>
#include <mutex>

#include "learner/model.hpp"
#include "learner/sogp.hpp"
#include "learner/transition_store.hpp"

namespace rtdyna::learner {

struct SogpModelConfig {
    std::size_t capacity = 100000;  // transitions kept for start states (and checkpoints)
    SogpConfig gp;                  // input/output dims and periods are set from the problem
};

class SogpModel final : public Model {
public:
    SogpModel(const Problem& p, const SogpModelConfig& cfg);

    std::unique_ptr<ModelReader> make_reader() override;
    void add(const Transition& t) noexcept override;
    void add_start_state(const StateVec& s) noexcept override { store_.add_start_state(s); }
    void publish() override;
    std::size_t size() const noexcept override { return store_.size(); }
    std::size_t start_count() const noexcept override { return store_.start_count(); }
    std::size_t published_size() const noexcept override { return published_n_.load(std::memory_order_relaxed); }
    std::uint64_t rebuilds() const noexcept override { return version_.load(std::memory_order_relaxed); }
    std::uint64_t dropped() const noexcept override { return store_.dropped(); }
    int neighbours() const noexcept override { return 0; }
    int basis_size() const noexcept { return working_.size(); }

private:
    class Reader;
    const ModelSpace space_;
    TransitionStore store_;
    Sogp working_;    // writer's
    Sogp published_;  // guarded by mu_
    std::size_t published_rows_ = 0, published_starts_ = 0;  // guarded by mu_
    std::mutex mu_;
    std::atomic<std::uint64_t> version_{0};
    std::atomic<std::size_t> published_n_{0};
};

}  // namespace rtdyna::learner

#pragma once
// The true plant as the planner's model (Figure 6's dashed "reference model" lines): predictions
// are env.step(s, a) exactly, with zero predicted spread. Experienced start states and states are
// kept in a TransitionStore as for the LWR model, so the start-state variants behave the same.
#include <atomic>
#include <memory>

#include "learner/model.hpp"
#include "learner/transition_store.hpp"

namespace rtdyna::learner {

class PerfectModel final : public Model {
public:
    // env must outlive the model and be stateless (several planners call it at once).
    PerfectModel(const Problem& p, const Environment& env, std::size_t capacity = 100000);

    std::unique_ptr<ModelReader> make_reader() override;
    void add(const Transition& t) noexcept override { store_.append(t); }
    void add_start_state(const StateVec& s) noexcept override { store_.add_start_state(s); }
    void publish() override;
    std::size_t size() const noexcept override { return store_.size(); }
    std::size_t start_count() const noexcept override { return store_.start_count(); }
    std::size_t published_size() const noexcept override { return published_n_.load(std::memory_order_acquire); }
    std::uint64_t rebuilds() const noexcept override { return publishes_.load(std::memory_order_relaxed); }
    std::uint64_t dropped() const noexcept override { return store_.dropped(); }
    int neighbours() const noexcept override { return 0; }

private:
    class Reader;
    const Environment& env_;
    ModelSpace space_;
    TransitionStore store_;
    // Published counts: rows/start states below them are complete (release/acquire).
    std::atomic<std::size_t> published_n_{0}, published_starts_{0};
    std::atomic<std::uint64_t> publishes_{0};
};

}  // namespace rtdyna::learner

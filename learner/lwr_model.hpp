#pragma once
// The LWR model of Section III-D: a TransitionStore, a kd-tree over it rebuilt off to the side and
// published by pointer, and per-planner readers that predict with Lwr<S, A>.
//
// How a planner never blocks and never reads a freed tree (hazard pointers):
//   * A Snapshot (tree + row count + start-state count) is immutable once published.
//   * The writer publishes with current_.exchange(new) and puts the old snapshot on a retired list.
//   * A reader pins: p = current_; loop { hazard[slot] = p; q = current_; if (q == p) break; p = q; }.
//     All of these are seq_cst. If the validating load saw p, the reader's hazard store precedes
//     in the single total order any later exchange that retires p, and the writer's scan of the
//     hazards follows its exchange, so the scan sees hazard[slot] == p and keeps p alive.
//     If the validation failed the reader retries with the newer pointer: wait-free in practice
//     (a rebuild happens about once a second), and the writer never waits for readers either.
//   * The writer frees a retired snapshot only when no hazard slot holds it. A reader holds at most
//     one snapshot, so at most P + 1 trees exist at a time.
//   * Store rows below a snapshot's count were written before the snapshot was published
//     (release by the exchange, acquire by the reader's load), and are never written again.
#include <array>
#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "learner/kd_tree.hpp"
#include "learner/lwr.hpp"
#include "learner/model.hpp"
#include "learner/transition_store.hpp"

namespace rtdyna::learner {

struct LwrConfig {
    std::size_t capacity = 100000;  // transitions, preallocated
    // Approximate search: nanoflann prunes a subtree when its squared lower bound × (1 + eps)
    // exceeds the current k-th squared distance. 0 = exact (the tests use that).
    float eps = 0.5f;
    double ridge = 1e-6;       // Tikhonov regularisation, relative to diag(AᵀA)
    std::size_t leaf_size = 12;
    // Eq. 12's distance the shorter way round on angle axes (the choice). false: plain
    // Euclidean distance on the wrapped coordinates, as the authors' grl (the ANN library) has it,
    // so that a neighbourhood never straddles ±π and the fit never unwraps across it. Inputs and
    // predicted angles are wrapped either way.
    bool periodic_distance = true;
    // The reward's fit: linear as Eq. 17 (the paper's), or quadratic in the state inputs
    // (Lwr::fit_reward_quadratic), which removes a local line's bias at a curved reward's peak.
    // The dynamics and termination are fitted linearly either way.
    enum class RewardFit : uint8_t { linear, quadratic };
    RewardFit reward_fit = RewardFit::linear;
    // How each tree answers kNN queries: KdTree::choose_search's verdict (the default), or the
    // scan or the walk forced, a diagnostic that measures where the two cost the same.
    KnnSearch search = KnnSearch::automatic;
    static constexpr int kMaxReaders = 64;
};

// How a model's published trees search (KdTree::choose_search), for benchmarks.
struct KnnSearchSummary {
    int trees = 0, scanned = 0;
    std::size_t points = 0;     // over all the trees
    double walk_fraction = -1;  // mean over the trees that were probed; -1: none was
};

// Builds the model for a problem's dimensions. nullptr with `error` set for an unsupported shape
// (supported: the four tasks' (dim S, dim A) = (2,1), (4,2), (6,1), (4,1), and (1,1) for tests).
std::unique_ptr<Model> make_lwr_model(const Problem& p, const LwrConfig& cfg, std::string* error = nullptr);

// The dimension-independent face of LwrModel (checkpoints, statistics).
class LwrModelBase : public Model {
public:
    virtual TransitionStore& store() noexcept = 0;
    virtual const TransitionStore& store() const noexcept = 0;
};

template <int S, int A>
class LwrModel final : public LwrModelBase {
public:
    using Core = Lwr<S, A>;
    static constexpr int D = Core::D;
    static constexpr int K = Core::K;
    // One kd-tree over the state coordinates per action (see knn below).
    using Tree = KdTree<S>;
    static_assert(K <= Tree::kMaxK, "the searches' buffers hold at most kMaxK neighbours");

    LwrModel(const Problem& p, const LwrConfig& cfg)
        : cfg_(cfg), space_(ModelSpace::from(p)), store_(space_, cfg.capacity) {
        if (!cfg.periodic_distance) space_.period.fill(0.0f);  // the search and the fit only
        for (auto& h : hazard_) h.store(nullptr);
        for (auto& u : slot_used_) u = false;
        // Squared scaled distance between the inputs of two actions (the action part of Eq. 12).
        for (int a = 0; a < kMaxActions; ++a)
            for (int b = 0; b < kMaxActions; ++b) {
                float g = 0;
                for (int j = 0; j < A; ++j) {
                    const double d = (space_.actions[a][j] - space_.actions[b][j]) * space_.inv_range[S + j];
                    g += static_cast<float>(d * d);
                }
                gap2_[a][b] = g;
            }
    }
    ~LwrModel() override {
        delete current_.load();
        for (Snapshot* s : retired_) delete s;
    }

    std::unique_ptr<ModelReader> make_reader() override {
        std::lock_guard<std::mutex> lock(slots_mu_);  // setup only
        for (int i = 0; i < LwrConfig::kMaxReaders; ++i) {
            if (!slot_used_[i]) {
                slot_used_[i] = true;
                return std::make_unique<Reader>(*this, i);
            }
        }
        return nullptr;
    }

    void add(const Transition& t) noexcept override { store_.append(t); }
    void add_start_state(const StateVec& s) noexcept override { store_.add_start_state(s); }

    void publish() override {
        const std::size_t n = store_.size();
        const std::size_t starts = store_.start_count();
        Snapshot* cur = current_.load(std::memory_order_relaxed);  // only this thread writes it
        if (cur && cur->n == n && cur->starts == starts) { reclaim(); return; }
        // A tree belongs to one snapshot; new start states alone also get a fresh one (rare).
        Snapshot* next = new Snapshot;
        next->n = n;
        next->starts = starts;
        std::array<std::vector<uint32_t>, kMaxActions> rows;  // the store rows of each action
        for (std::size_t i = 0; i < n; ++i) rows[static_cast<std::size_t>(store_.raw(i).a)].push_back(static_cast<uint32_t>(i));
        for (int a = 0; a < space_.action_count; ++a) {
            const auto& rows_a = rows[static_cast<std::size_t>(a)];
            if (rows_a.empty()) continue;
            auto tree = std::make_unique<Tree>(store_.input(0), rows_a.size(), TransitionStore::kStride, cfg_.leaf_size, rows_a.data());
            tree->choose_search(K, cfg_.eps, space_.period.data(), cfg_.search);
            next->trees[static_cast<std::size_t>(a)] = std::move(tree);
        }
        Snapshot* old = current_.exchange(next, std::memory_order_seq_cst);
        rebuilds_.fetch_add(1, std::memory_order_relaxed);
        if (old) retired_.push_back(old);
        reclaim();
    }

    std::size_t size() const noexcept override { return store_.size(); }
    std::size_t start_count() const noexcept override { return store_.start_count(); }
    std::size_t published_size() const noexcept override { return published_n_.load(std::memory_order_relaxed); }
    std::uint64_t rebuilds() const noexcept override { return rebuilds_.load(std::memory_order_relaxed); }
    std::uint64_t dropped() const noexcept override { return store_.dropped(); }
    int neighbours() const noexcept override { return K; }

    TransitionStore& store() noexcept override { return store_; }
    const TransitionStore& store() const noexcept override { return store_; }
    const LwrConfig& config() const noexcept { return cfg_; }
    // The published trees and how they search. Writer thread, or once nothing publishes any more
    // (benchmarks).
    KnnSearchSummary search_summary() const noexcept {
        KnnSearchSummary out;
        const Snapshot* cur = current_.load();
        if (!cur) return out;
        double f = 0;
        int probed = 0;
        for (const auto& t : cur->trees) {
            if (!t) continue;
            ++out.trees;
            out.points += t->size();
            if (t->scans()) ++out.scanned;
            if (t->walk_fraction() >= 0) { f += t->walk_fraction(); ++probed; }
        }
        if (probed) out.walk_fraction = f / probed;
        return out;
    }
    // Trees alive right now (published + retired but still pinned): the test of the bound P + 1.
    std::size_t live_snapshots() const noexcept { return retired_.size() + (current_.load() ? 1 : 0); }

private:
    // Immutable once published. trees[a]: the store rows of action a (searches return row numbers).
    struct Snapshot {
        std::array<std::unique_ptr<Tree>, kMaxActions> trees;
        std::size_t n = 0;
        std::size_t starts = 0;
    };

    class Reader final : public ModelReader {
    public:
        Reader(LwrModel& m, int slot) : m_(m), slot_(slot) {}
        ~Reader() override {
            m_.hazard_[slot_].store(nullptr);
            std::lock_guard<std::mutex> lock(m_.slots_mu_);
            m_.slot_used_[slot_] = false;
        }
        void refresh() noexcept override {
            Snapshot* p = m_.current_.load(std::memory_order_seq_cst);
            for (;;) {
                m_.hazard_[slot_].store(p, std::memory_order_seq_cst);
                Snapshot* q = m_.current_.load(std::memory_order_seq_cst);
                if (q == p) break;
                p = q;
            }
            snap_ = p;
        }
        std::size_t size() const noexcept override { return snap_ ? snap_->n : 0; }

        PredictStatus predict(const StateVec& s, int a, Readout mode, rt::Rng& rng, Prediction& out) noexcept override {
            if (!snap_ || snap_->n == 0) return PredictStatus::no_model;
            if (snap_->n < static_cast<std::size_t>(K)) return PredictStatus::too_few_neighbours;
            if (a < 0 || a >= m_.space_.action_count) return PredictStatus::bad_input;
            for (int j = 0; j < S; ++j)
                if (!std::isfinite(s[j])) return PredictStatus::bad_input;
            float q[D];
            m_.space_.input(s, a, q);
            uint32_t idx[K];
            float d2[K];
            const int n = search(q, a, idx, d2);
            if (n < K) return PredictStatus::too_few_neighbours;
            typename Core::Fit fit;
            const PredictStatus st = Core::fit(q, m_.store_, idx, d2, m_.space_.period.data(), m_.cfg_.ridge, fit,
                                                 m_.cfg_.reward_fit == LwrConfig::RewardFit::quadratic);
            if (st != PredictStatus::ok) return st;
            Core::readout(m_.space_, s, fit, mode, rng, out);
            return PredictStatus::ok;
        }

        // For benchmarks and tests: the kNN half of predict (q receives the scaled input).
        int knn(const StateVec& s, int a, uint32_t* idx, float* d2, float* q) const noexcept {
            if (!snap_ || snap_->n == 0) return 0;
            m_.space_.input(s, a, q);
            return search(q, a, idx, d2);
        }

    private:
        // The k nearest store rows of q = [s, a] under Eq. 12's distance (periodic on angles).
        // A point of action b is at d² = d_state² + gap²(a, b), so the search runs in the tree of
        // action a first and in the tree of another action b only when gap²(a, b) can still beat
        // the current k-th distance (with discrete actions a whole action step apart, rarely).
        // The result is the same set a single tree over [s, a] would give (same ε guarantee),
        // at a fraction of the cost: smaller trees of lower dimension, and no kd-tree splits on
        // the action coordinates, whose many ties force a single tree to visit both sides.
        int search(const float* q, int a, uint32_t* idx, float* d2) const noexcept {
            const float eps = m_.cfg_.eps;
            const float* period = m_.space_.period.data();
            int n = 0;
            if (const Tree* t = snap_->trees[static_cast<std::size_t>(a)].get()) n = t->knn_periodic(q, K, eps, period, idx, d2);
            for (int b = 0; b < m_.space_.action_count; ++b) {
                const Tree* t = snap_->trees[static_cast<std::size_t>(b)].get();
                if (b == a || !t) continue;
                const float g = m_.gap2_[a][b];
                if (n == K && g * (1.0f + eps) >= d2[n - 1]) continue;  // cannot contribute
                uint32_t bi[K];
                float bd[K];
                const int nb = t->knn_periodic(q, K, eps, period, bi, bd);
                for (int i = 0; i < nb; ++i) bd[i] += g;
                n = Tree::merge_disjoint(idx, d2, n, K, bi, bd, nb);
            }
            return n;
        }

    public:

        bool random_start_state(rt::Rng& rng, StateVec& s) const noexcept override {
            return snap_ && m_.store_.draw_start_state(rng, snap_->starts, snap_->n, s);
        }
        bool random_state(rt::Rng& rng, StateVec& s) const noexcept override {
            return snap_ && m_.store_.draw_state(rng, snap_->n, s);
        }

    private:
        LwrModel& m_;
        int slot_;
        Snapshot* snap_ = nullptr;
    };

    // Writer thread: free retired snapshots that no reader has pinned.
    void reclaim() {
        std::size_t keep = 0;
        for (Snapshot* r : retired_) {
            bool pinned = false;
            for (auto& h : hazard_)
                if (h.load(std::memory_order_seq_cst) == r) { pinned = true; break; }
            if (pinned) retired_[keep++] = r;
            else delete r;
        }
        retired_.resize(keep);
        Snapshot* cur = current_.load(std::memory_order_relaxed);
        published_n_.store(cur ? cur->n : 0, std::memory_order_relaxed);
    }

    LwrConfig cfg_;
    ModelSpace space_;
    TransitionStore store_;
    std::atomic<Snapshot*> current_{nullptr};
    std::array<std::atomic<Snapshot*>, LwrConfig::kMaxReaders> hazard_;
    std::vector<Snapshot*> retired_;  // writer thread only
    std::atomic<std::uint64_t> rebuilds_{0};
    std::atomic<std::size_t> published_n_{0};
    float gap2_[kMaxActions][kMaxActions];
    std::mutex slots_mu_;  // make_reader / ~Reader only (setup and teardown)
    bool slot_used_[LwrConfig::kMaxReaders];

public:
    using ReaderType = Reader;
};

}  // namespace rtdyna::learner

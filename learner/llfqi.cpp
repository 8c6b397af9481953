#include "learner/llfqi.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include <pthread.h>
#include <sched.h>

#include "learner/kd_tree.hpp"
#include "learner/transition_store.hpp"

namespace rtdyna::learner {
namespace {

template <int S, int A>
class Llfqi final : public LlfqiAgent {
public:
    static constexpr int D = S + A;  // input dimension, Eq. 9
    static constexpr int K = 4 * D;  // neighbours, Eq. 10
    static constexpr int P = D + 1;  // regression parameters
    using Tree = KdTree<D>;

    // The cached local model of one (sample, next action): Q̂ = Σ_i g_i v[idx_i] (Eqs. 22-23).
    struct Cache {
        uint32_t idx[K];
        float g[K];
        uint32_t n = 0;  // 0: no neighbours yet, Q̂ = 0
    };
    // Free timing: see rebuild_loop().
    struct Slot {
        std::unique_ptr<Tree> tree;  // null before the first rebuild: every fit is empty, Q̂ = 0
        std::size_t n = 0;           // rows in the tree
        std::vector<Cache> caches;   // capacity × |A|, preallocated; empty for an unused slot
    };
    struct alignas(64) Epoch {
        std::atomic<uint64_t> v{0};  // odd while its reader is inside a section
    };
    static constexpr int kBatch = 64;

    Llfqi(const Problem& p, const LlfqiConfig& cfg)
        : p_(p),
          cfg_(cfg),
          sp_(ModelSpace::from(p)),
          store_(sp_, cfg.capacity),
          n_actions_(p.action_count),
          values_(new std::atomic<float>[cfg.capacity]),
          counts_(new std::atomic<uint64_t>[static_cast<std::size_t>(std::max(1, cfg.evaluators))]),
          epochs_(new Epoch[static_cast<std::size_t>(1 + std::max(1, cfg.evaluators))]) {
        for (std::size_t i = 0; i < cfg.capacity; ++i) values_[i].store(0.0f, std::memory_order_relaxed);
        // Free timing double-buffers the caches (see rebuild_loop()); lockstep and inline rebuild
        // in place and need one. Value-initialised: every page is touched here, at setup.
        buffers_ = cfg_.timing == LlfqiTiming::free ? 2 : 1;
        for (int b = 0; b < buffers_; ++b)
            slots_[b].caches.resize(cfg.capacity * static_cast<std::size_t>(p.action_count));
        const int n_eval = std::max(1, cfg_.evaluators);
        for (int i = 0; i < n_eval; ++i) {
            rngs_.emplace_back(cfg_.seed + 0x9E37u * static_cast<uint64_t>(i + 1));
            counts_[static_cast<std::size_t>(i)].store(0, std::memory_order_relaxed);
        }
    }
    ~Llfqi() override { stop(); }

    const char* name() const noexcept override { return "llfqi"; }
    // Agent thread.
    void action_values(const StateVec& s, double* q) noexcept override { evaluate_published(s, probe_, q); }
    std::size_t samples() const noexcept override { return store_.size(); }
    double target_value(std::size_t j) const noexcept override {
        return j < cfg_.capacity ? values_[j].load(std::memory_order_relaxed) : 0.0;
    }

    void export_samples(std::vector<Transition>& transitions, std::vector<float>& targets) const override {
        // ready_ (acquire) covers each row's store append and its first target (add_sample).
        const std::size_t n = ready_.load(std::memory_order_acquire);
        transitions.resize(n);
        targets.resize(n);
        for (std::size_t j = 0; j < n; ++j) {
            transitions[j] = store_.raw(j);
            targets[j] = values_[j].load(std::memory_order_relaxed);
        }
    }

    bool import_samples(const Transition* t, const float* v, std::size_t n, std::string* error) override {
        const auto fail = [&](const std::string& e) {
            if (error) *error = e;
            return false;
        };
        if (running_.load() || store_.size() != 0) return fail("llfqi can import samples only into a fresh, unstarted agent");
        if (n > cfg_.capacity)
            return fail(std::to_string(n) + " samples exceed the llfqi capacity of " + std::to_string(cfg_.capacity));
        for (std::size_t j = 0; j < n; ++j)
            if (!std::isfinite(v[j])) return fail("sample " + std::to_string(j) + " has a non-finite target");
        for (std::size_t j = 0; j < n; ++j) {
            const StoreError e = store_.append(t[j]);
            if (e != StoreError::ok)
                return fail("sample " + std::to_string(j) + " refused by the store: " + to_string(e));
            note_reward(t[j].r);
            values_[j].store(v[j], std::memory_order_relaxed);
        }
        ready_.store(n, std::memory_order_release);
        // No other thread yet: the in-place rebuild of lockstep/inline (and unstarted free
        // timing) fits every row's caches against a tree over all of them.
        if (n > 0) rebuild_in_place(n);
        return true;
    }

    // Setup thread (not real-time). Free timing: the evaluators and the rebuild thread.
    void start() override {
        if (cfg_.timing == LlfqiTiming::inline_ || running_.exchange(true)) return;
        for (int i = 0; i < cfg_.evaluators; ++i) {
            threads_.emplace_back([this, i] { eval_loop(i); });
            if (!cfg_.cpus.empty()) pin(threads_.back(), cfg_.cpus[static_cast<std::size_t>(i) % cfg_.cpus.size()]);
        }
        if (cfg_.timing == LlfqiTiming::free) {
            threads_.emplace_back([this] { rebuild_loop(); });
            if (!cfg_.cpus.empty()) pin(threads_.back(), -1);
        }
    }
    void stop() noexcept override {
        running_.store(false);
        for (auto& t : threads_)
            if (t.joinable()) t.join();
        threads_.clear();
    }

    // --- agent thread (Algorithm 3, lines 3-12) ---
    // Real-time safe in every timing once start()ed: a kNN query and |A| small fixed-size
    // solves per call, no allocation, no lock, no wait (the section marks are two stores).
    int begin_episode(const StateVec& s0, bool test_trial, rt::Rng& rng) noexcept override {
        test_ = test_trial;
        ++stats_.episodes;
        s_ = s0;
        double q[kMaxActions];
        evaluate_published(s0, next_, q);
        a_ = choose(q, test_ ? 0.0 : p_.epsilon, rng);
        return a_;
    }

    int step(double r, const StateVec& s_next, bool terminal, rt::Rng& rng) noexcept override {
        ++stats_.control_steps;
        double q[kMaxActions] = {};
        if (!terminal) evaluate_published(s_next, next_, q);  // lines 6-8
        if (!test_) {
            Transition t;
            t.s = s_;
            t.a = a_;
            t.s_next = s_next;
            t.r = r;
            t.terminal = terminal;
            add_sample(t, q);  // line 9
            ++stats_.td_updates;
        }
        s_ = s_next;
        a_ = choose(q, test_ ? 0.0 : p_.epsilon, rng);  // line 10
        return a_;
    }

    void end_episode(bool) noexcept override {}

    // Lockstep / inline: the rebuild (when due) and the K updates of this control step, on the
    // agent's thread. Free timing: nothing once start()ed (the rebuild thread and the evaluators
    // run on their own); before start() it rebuilds inline when due (setup, e.g. learn's rate
    // calibration), which allocates and is not for the control thread.
    void tick(const TickInfo& info) noexcept override {
        if (info.test_trial) return;  // test trials: no learning (Section VI)
        if (cfg_.timing == LlfqiTiming::free) {
            if (!running_.load(std::memory_order_relaxed) && rebuild_due(ready_.load(std::memory_order_acquire)))
                rebuild_in_place(ready_.load(std::memory_order_acquire));
            return;
        }
        const std::size_t n = ready_.load(std::memory_order_relaxed);
        if (rebuild_due(n)) rebuild_in_place(n);
        const uint64_t k = cfg_.k_per_step;
        if (cfg_.timing == LlfqiTiming::inline_) {
            const Cache* caches = slots_[0].caches.data();
            for (uint64_t i = 0; i < k; ++i) evaluate_one(rngs_[0], 0, caches);
        } else if (k > 0) {
            const uint64_t target = granted_.fetch_add(k, std::memory_order_acq_rel) + k;
            while (done_.load(std::memory_order_acquire) < target) std::this_thread::yield();
        }
    }

    uint64_t evaluator_updates() const noexcept override {
        uint64_t updates = 0;
        for (int i = 0; i < std::max(1, cfg_.evaluators); ++i)
            updates += counts_[static_cast<std::size_t>(i)].load(std::memory_order_relaxed);
        return updates;
    }

    AgentStats stats() const noexcept override {
        AgentStats s = stats_;
        s.planning_updates = evaluator_updates();
        s.add_extra("k_per_step", static_cast<double>(cfg_.k_per_step));
        s.add_extra("samples", static_cast<double>(store_.size()));
        s.add_extra("rebuilds", static_cast<double>(rebuilds_.load(std::memory_order_relaxed)));
        s.add_extra("fit_failures", static_cast<double>(fit_failures_.load(std::memory_order_relaxed)));
        return s;
    }

private:
    // LWR in value space at (s, a): the k neighbours among the tree's samples and the coefficients
    // g with Q̂ = Σ g_i v_i (the intercept of Eqs. 15-17 with inputs relative to the query).
    // Any thread holding `tree` (a read-side section, or the rebuilder's own new tree).
    void fit(const StateVec& s, int a, const Tree* tree, Cache& c) noexcept {
        c.n = 0;
        if (!tree) return;
        float q[D];
        sp_.input(s, a, q);
        float d2[K];
        const int n = tree->knn_periodic(q, K, cfg_.knn_eps, sp_.period.data(), c.idx, d2);
        if (n <= 0) return;
        const double h2 = d2[n - 1];  // Eq. 14: h = max d
        const double inv_h2 = h2 > 0 ? 1.0 / h2 : 0.0;
        double w[K];
        double wsum2 = 0;
        for (int i = 0; i < n; ++i) {
            w[i] = std::exp(-0.5 * d2[i] * inv_h2);  // Eq. 13: sqrt(exp(-(d/h)^2))
            wsum2 += w[i] * w[i];
        }
        if (n < P) {  // too few points for a local linear fit: a weighted average
            for (int i = 0; i < n; ++i) c.g[i] = static_cast<float>(w[i] * w[i] / wsum2);
            c.n = static_cast<uint32_t>(n);
            return;
        }
        Eigen::Matrix<double, K, P> Am = Eigen::Matrix<double, K, P>::Zero();
        for (int i = 0; i < n; ++i) {
            const float* x = store_.input(c.idx[i]);
            for (int j = 0; j < D; ++j) {
                float z = x[j] - q[j];
                const float per = sp_.period[j];
                if (per > 0) {
                    if (z > 0.5f * per) z -= per;
                    else if (z < -0.5f * per) z += per;
                }
                Am(i, j) = w[i] * z;
            }
            Am(i, D) = w[i];  // Eq. 15: A = W [N_I, 1]
        }
        Eigen::Matrix<double, P, P> M = Am.transpose() * Am;  // Eq. 16 / 22
        // Tikhonov on the slopes only: with neighbours that coincide (a plant at rest, a repeated
        // start state) a slope column is collinear with the intercept, and a ridge on both would
        // split a constant between them and halve it. Penalising only the slopes keeps Σ g = 1,
        // so constants are reproduced exactly.
        for (int j = 0; j < D; ++j) M(j, j) += cfg_.ridge * M(j, j) + 1e-9 * M(D, D);
        M(D, D) += 1e-12;
        const Eigen::LLT<Eigen::Matrix<double, P, P>> llt(M);
        if (llt.info() != Eigen::Success) {
            fit_failures_.fetch_add(1, std::memory_order_relaxed);
            return;
        }
        const Eigen::Matrix<double, P, 1> z = llt.solve(Eigen::Matrix<double, P, 1>::Unit(D));
        // Eq. 23 at the query: Q̂ = e_Dᵀ (AᵀA)⁻¹ Aᵀ W v  ⇒  g_i = w_i (A_i · z)
        for (int i = 0; i < n; ++i) c.g[i] = static_cast<float>(w[i] * Am.row(i).dot(z));
        c.n = static_cast<uint32_t>(n);
    }

    double value(const Cache& c) const noexcept {
        double q = 0;
        for (uint32_t i = 0; i < c.n; ++i) q += c.g[i] * values_[c.idx[i]].load(std::memory_order_relaxed);
        return q;
    }

    void evaluate(const StateVec& s, const Tree* tree, Cache* caches, double* q) noexcept {
        for (int a = 0; a < n_actions_; ++a) {
            fit(s, a, tree, caches[a]);
            q[a] = value(caches[a]);
        }
    }
    // Agent thread: evaluate() on the published tree, inside a read-side section (free timing
    // may switch slots meanwhile; see rebuild_loop()).
    void evaluate_published(const StateVec& s, Cache* caches, double* q) noexcept {
        const Slot& sl = enter(agent_epoch());
        evaluate(s, sl.tree.get(), caches, q);
        leave(agent_epoch());
    }

    // Agent thread (or import before start()): widen the reward range that bounds target().
    void note_reward(double r) noexcept {
        if (r < r_min_.load(std::memory_order_relaxed)) r_min_.store(r, std::memory_order_relaxed);
        if (r > r_max_.load(std::memory_order_relaxed)) r_max_.store(r, std::memory_order_relaxed);
    }

    // Σ_a' π(s', a') Q̂(s', a') for the ε-greedy policy of Eq. 2 (ties share the greedy mass).
    double expected(const double* q, double eps) const noexcept {
        double best = q[0];
        for (int a = 1; a < n_actions_; ++a) best = std::max(best, q[a]);
        int ties = 0;
        for (int a = 0; a < n_actions_; ++a) ties += q[a] == best;
        double e = 0;
        for (int a = 0; a < n_actions_; ++a) {
            const double pi = eps / n_actions_ + (q[a] == best ? (1.0 - eps) / ties : 0.0);
            e += pi * q[a];
        }
        return e;
    }

    int choose(const double* q, double eps, rt::Rng& rng) const noexcept {
        if (eps > 0 && rng.uniform() < eps) return static_cast<int>(rng.below(static_cast<uint32_t>(n_actions_)));
        double best = q[0];
        for (int a = 1; a < n_actions_; ++a) best = std::max(best, q[a]);
        int ties = 0;
        for (int a = 0; a < n_actions_; ++a) ties += q[a] == best;
        int pick = ties > 1 ? static_cast<int>(rng.below(static_cast<uint32_t>(ties))) : 0;
        for (int a = 0; a < n_actions_; ++a)
            if (q[a] == best && pick-- == 0) return a;
        return 0;
    }

    double target(const Transition& t, const double* q) const noexcept {
        if (t.terminal) return t.r;  // absorbing: no bootstrap
        const double v = t.r + p_.gamma * expected(q, p_.epsilon);
        // Local linear fits extrapolate (some g < 0, Σ|g| > 1), and with many refreshes per
        // control step fitted value iteration can then run away. No return can leave the range
        // of discounted sums of the rewards seen so far, where an episode may also end in an
        // absorbing state worth 0: clamp to it (NaN becomes the lower end).
        const double lo = std::min(0.0, r_min_.load(std::memory_order_relaxed)) / (1.0 - p_.gamma);
        const double hi = std::max(0.0, r_max_.load(std::memory_order_relaxed)) / (1.0 - p_.gamma);
        return v >= lo ? (v <= hi ? v : hi) : lo;
    }

    // Agent thread. The new row's caches (next_, fitted on the agent's current tree) go into
    // every buffer: rows at or above ready_ are written by the agent only, in both buffers, so a
    // rebuild that started before this row existed still publishes a buffer that holds it (see
    // rebuild_loop()). Row j becomes readable by the evaluators with ready_ = j + 1 (release).
    void add_sample(const Transition& t, const double* q) noexcept {
        if (store_.append(t) != StoreError::ok) return;  // full or invalid: counted by the store
        note_reward(t.r);
        const std::size_t j = store_.size() - 1;
        for (int b = 0; b < buffers_; ++b) {
            Cache* dst = &slots_[b].caches[j * static_cast<std::size_t>(n_actions_)];
            for (int a = 0; a < n_actions_; ++a) dst[a] = next_[a];
        }
        values_[j].store(static_cast<float>(target(t, q)), std::memory_order_relaxed);
        ready_.store(j + 1, std::memory_order_release);  // evaluators read rows below ready_
    }

    // Algorithm 3, lines 15-19: refresh one random sample's target from its cached local models
    // in `caches` (the buffer of the slot the caller's section entered, or the only one).
    void evaluate_one(rt::Rng& rng, int thread, const Cache* caches) noexcept {
        const std::size_t n = ready_.load(std::memory_order_acquire);
        if (n == 0) return;
        const std::size_t j = rng.below(static_cast<uint32_t>(n));
        const Transition& t = store_.raw(j);
        double q[kMaxActions] = {};
        if (!t.terminal) {
            const Cache* c = &caches[j * static_cast<std::size_t>(n_actions_)];
            for (int a = 0; a < n_actions_; ++a) q[a] = value(c[a]);
        }
        values_[j].store(static_cast<float>(target(t, q)), std::memory_order_relaxed);
        counts_[static_cast<std::size_t>(thread)].fetch_add(1, std::memory_order_relaxed);
    }

    void eval_loop(int i) noexcept {
        rt::Rng& rng = rngs_[static_cast<std::size_t>(i)];
        if (cfg_.timing == LlfqiTiming::free) {
            // One read-side section per batch: the section marks cost two stores, the rebuilder
            // waits for at most one batch.
            Epoch& e = epochs_[static_cast<std::size_t>(1 + i)];
            while (running_.load(std::memory_order_relaxed)) {
                const Slot& sl = enter(e);
                const bool empty = ready_.load(std::memory_order_acquire) == 0;
                if (!empty)
                    for (int b = 0; b < kBatch; ++b) evaluate_one(rng, i, sl.caches.data());
                leave(e);
                if (empty) std::this_thread::sleep_for(std::chrono::milliseconds(1));  // nothing to refresh yet
            }
            return;
        }
        const Cache* caches = slots_[0].caches.data();
        while (running_.load(std::memory_order_relaxed)) {
            uint64_t t = claimed_.load(std::memory_order_relaxed);
            if (t < granted_.load(std::memory_order_acquire)) {
                if (claimed_.compare_exchange_weak(t, t + 1, std::memory_order_acq_rel)) {
                    evaluate_one(rng, i, caches);
                    done_.fetch_add(1, std::memory_order_release);
                }
                continue;
            }
            std::this_thread::yield();
        }
    }

    // Rebuild schedule: the new samples reach rebuild_every_s of experience and rebuild_fraction
    // of the tree. Called by the thread that rebuilds (the only writer of tree_n_).
    bool rebuild_due(std::size_t n) const noexcept {
        if (n == tree_n_) return false;
        const double per_s = 1.0 / p_.control_step_s;
        const double need = std::max({1.0, per_s * cfg_.rebuild_every_s, cfg_.rebuild_fraction * double(tree_n_)});
        return tree_n_ == 0 || double(n - tree_n_) >= need;
    }

    // Rows [0, n) of `sl`'s buffer recomputed against `tree`.
    void fit_all(std::size_t n, const Tree* tree, Slot& sl) noexcept {
        for (std::size_t j = 0; j < n; ++j) {
            const Transition& t = store_.raw(j);
            Cache* c = &sl.caches[j * static_cast<std::size_t>(n_actions_)];
            for (int a = 0; a < n_actions_; ++a) {
                if (t.terminal) c[a].n = 0;
                else fit(t.s_next, a, tree, c[a]);
            }
        }
    }

    // Lockstep / inline (and free timing before start()): a new tree over the first n samples and
    // every cache recomputed in place, on the agent's thread. Nobody else reads meanwhile: in
    // lockstep the evaluators hold no ticket (the agent waited for all of them in the previous
    // tick and grants new ones only after this returns); inline and unstarted free timing have no
    // other threads. Allocates (the tree): not on the real-time path.
    void rebuild_in_place(std::size_t n) noexcept {
        Slot& sl = slots_[cur_.load(std::memory_order_relaxed)];
        try {
            sl.tree = std::make_unique<Tree>(store_.input(0), n, TransitionStore::kStride);
            sl.tree->choose_search(K, cfg_.knn_eps, sp_.period.data());
        } catch (...) {
            return;  // out of memory for a tree: keep the old tree and caches (still consistent)
        }
        sl.n = n;
        tree_n_ = n;
        rebuilds_.fetch_add(1, std::memory_order_relaxed);
        fit_all(n, sl.tree.get(), sl);
    }

    // --- free timing: the rebuild thread, double buffering and quiescent states ---
    //
    // Two slots, each a kd-tree and a full cache buffer; cur_ names the published one. Readers
    // (the agent in begin_episode/step/action_values, each evaluator per batch of updates) enter
    // a read-side section: they make their epoch odd (seq_cst), load cur_ (seq_cst) and use that
    // slot's tree and buffer only, then make the epoch even again (release). The rebuild thread is
    // the only writer of cur_ and of the trees, and the only one that waits:
    //
    //   1. n = ready_ (acquire). Rows below n have their caches in both buffers (add_sample); rows
    //      at or above n will be written by the agent alone. The two never write the same row.
    //   2. Into the unpublished slot: a new tree over rows [0, n) (replacing, and so freeing, the
    //      slot's old tree), then its buffer's rows [0, n) refitted against it. No reader is in
    //      this slot (invariant, established by step 4 of the previous round, or no threads yet).
    //      Rows appended meanwhile land in this buffer too, with caches fitted on the old tree:
    //      valid local models (indices below their own row, targets in values_), refreshed by
    //      the next rebuild. None is lost.
    //   3. cur_ = that slot (seq_cst): every section entered from now on uses it.
    //   4. Grace period: for every reader whose epoch is odd at a seq_cst load after step 3, wait
    //      until it changes. A reader whose epoch reads even, or whose section has since ended,
    //      cannot still be in the old slot: in the seq_cst order its next section's epoch store,
    //      and so its load of cur_, comes after step 3's store. The old slot is then unread, and
    //      the invariant of step 2 holds for the next round, which rewrites it.
    // Readers never wait: a reader may be one rebuild behind for the rest of its section, never
    // in a slot being rewritten. values_ is one array shared by both slots (an atomic each).

    Epoch& agent_epoch() noexcept { return epochs_[0]; }

    // The reader owning `e` only. Returns the slot to use until leave(e).
    const Slot& enter(Epoch& e) noexcept {
        e.v.store(e.v.load(std::memory_order_relaxed) + 1, std::memory_order_seq_cst);
        return slots_[cur_.load(std::memory_order_seq_cst)];
    }
    static void leave(Epoch& e) noexcept {
        e.v.store(e.v.load(std::memory_order_relaxed) + 1, std::memory_order_release);
    }

    void rebuild_loop() noexcept {
        while (running_.load(std::memory_order_relaxed)) {
            const std::size_t n = ready_.load(std::memory_order_acquire);
            if (!rebuild_due(n)) {
                std::this_thread::sleep_for(std::chrono::milliseconds(2));  // polls: the agent must not wake us
                continue;
            }
            const int next = 1 - cur_.load(std::memory_order_relaxed);
            Slot& sl = slots_[next];
            try {
                sl.tree = std::make_unique<Tree>(store_.input(0), n, TransitionStore::kStride);
                sl.tree->choose_search(K, cfg_.knn_eps, sp_.period.data());
            } catch (...) {
                std::this_thread::sleep_for(std::chrono::milliseconds(100));  // out of memory: retry later
                continue;
            }
            fit_all(n, sl.tree.get(), sl);
            if (cfg_.publish_delay_us > 0) std::this_thread::sleep_for(std::chrono::microseconds(cfg_.publish_delay_us));
            sl.n = n;
            tree_n_ = n;
            cur_.store(next, std::memory_order_seq_cst);
            rebuilds_.fetch_add(1, std::memory_order_relaxed);
            wait_for_readers();
        }
    }

    void wait_for_readers() noexcept {
        const int readers = 1 + std::max(1, cfg_.evaluators);
        for (int r = 0; r < readers; ++r) {
            std::atomic<uint64_t>& v = epochs_[static_cast<std::size_t>(r)].v;
            const uint64_t seen = v.load(std::memory_order_seq_cst);
            if ((seen & 1) == 0) continue;
            while (v.load(std::memory_order_acquire) == seen && running_.load(std::memory_order_relaxed))
                std::this_thread::yield();
        }
    }

    // Pins to one cpu, or (cpu < 0) to every cpu of the config: the rebuild thread shares the
    // evaluators' cores, never the control core. Best effort.
    void pin(std::thread& t, int cpu) const noexcept {
        cpu_set_t set;
        CPU_ZERO(&set);
        if (cpu >= 0) CPU_SET(cpu, &set);
        else
            for (int c : cfg_.cpus) CPU_SET(c, &set);
        pthread_setaffinity_np(t.native_handle(), sizeof(set), &set);
    }

    Problem p_;
    LlfqiConfig cfg_;
    ModelSpace sp_;
    TransitionStore store_;
    int n_actions_;
    std::unique_ptr<std::atomic<float>[]> values_;  // the targets: one atomic each (Section IV-C)
    std::unique_ptr<std::atomic<uint64_t>[]> counts_;
    std::unique_ptr<Epoch[]> epochs_;  // [0] the agent, [1 + i] evaluator i
    std::vector<rt::Rng> rngs_;
    Slot slots_[2];
    int buffers_ = 1;
    std::atomic<int> cur_{0};
    std::size_t tree_n_ = 0;  // rows in the newest tree (the rebuilding thread's)
    std::atomic<uint64_t> rebuilds_{0};
    std::atomic<std::size_t> ready_{0};
    std::atomic<uint64_t> fit_failures_{0};
    // Rewards seen (agent thread writes, evaluators read): the bounds of any return, for target().
    std::atomic<double> r_min_{std::numeric_limits<double>::infinity()};
    std::atomic<double> r_max_{-std::numeric_limits<double>::infinity()};
    // agent
    StateVec s_{};
    int a_ = 0;
    bool test_ = false;
    Cache next_[kMaxActions];
    Cache probe_[kMaxActions];
    AgentStats stats_;
    // threads
    std::vector<std::thread> threads_;
    std::atomic<bool> running_{false};
    std::atomic<uint64_t> granted_{0}, claimed_{0}, done_{0};
};

}  // namespace

std::unique_ptr<LlfqiAgent> make_llfqi(const Problem& p, const LlfqiConfig& cfg, std::string* error) {
    auto fail = [&](const std::string& e) -> std::unique_ptr<LlfqiAgent> {
        if (error) *error = e;
        return nullptr;
    };
    if (p.action_count <= 0 || p.action_count > kMaxActions) return fail("problem has no valid action set");
    if (cfg.capacity < 1 || cfg.capacity > (1u << 31)) return fail("llfqi capacity must be in [1, 2^31]");
    if (cfg.timing != LlfqiTiming::inline_ && (cfg.evaluators < 1 || cfg.evaluators > LlfqiConfig::kMaxEvaluators))
        return fail("llfqi needs 1 to " + std::to_string(LlfqiConfig::kMaxEvaluators) + " evaluation threads (got " +
                    std::to_string(cfg.evaluators) + ")");
    if (!(p.control_step_s > 0)) return fail("problem has no control step");
    const int s = p.state_dim, a = p.action_dim;
    if (s == 2 && a == 1) return std::make_unique<Llfqi<2, 1>>(p, cfg);  // pendulum
    if (s == 4 && a == 2) return std::make_unique<Llfqi<4, 2>>(p, cfg);  // two-link
    if (s == 6 && a == 1) return std::make_unique<Llfqi<6, 1>>(p, cfg);  // cart-double-pole
    if (s == 4 && a == 1) return std::make_unique<Llfqi<4, 1>>(p, cfg);  // cart-pole
    if (s == 1 && a == 1) return std::make_unique<Llfqi<1, 1>>(p, cfg);  // tests
    return fail("no LLFQI compiled for dim S = " + std::to_string(s) + ", dim A = " + std::to_string(a));
}

}  // namespace rtdyna::learner

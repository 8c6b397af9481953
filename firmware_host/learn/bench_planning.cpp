// `learn bench-planning` (see bench_planning.hpp).
//
// The model: model_size transitions of random-action episodes of the task's trial length, half
// of them started at the task's start distribution and half at states drawn uniformly within
// the task's ranges (so that a large model covers the state space like a long learning run's).
// The planners: DYNA's default setup (stochastic readout, experienced start states, α/10, ε of
// Table I) writing into a 2^22-weight table, on the fixed, published model (no rebuilds).
#include "firmware_host/learn/bench_planning.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "firmware_host/common/task_registry.hpp"
#include "firmware_host/learn/lwr_options.hpp"
#include "learner/dyna.hpp"
#include "learner/dyna_planner.hpp"
#include "learner/lwr_model.hpp"
#include "learner/q_function.hpp"
#include "learner/tile_coding.hpp"
#include "learner/weight_table.hpp"
#include "rt/periodic_loop.hpp"

namespace rtdyna::fw::learn {

using namespace rtdyna::learner;

namespace {
double thread_cpu_s() noexcept { return 1e-9 * static_cast<double>(rt::thread_cpu_ns()); }

// This core's clock in GHz, from a chain of dependent integer adds (one per cycle on the x86-64
// and AArch64 cores we know), timed in the thread's CPU time; the best of three tries. Why: this
// VM has no hardware counters, so instructions per cycle of a planning update can only be had
// from callgrind's instructions per update, the updates per CPU-second and this clock.
// 0 on other architectures.
#if defined(__x86_64__)
#define RTDYNA_ADD1 "add $1, %0\n\t"
#elif defined(__aarch64__)
#define RTDYNA_ADD1 "add %0, %0, #1\n\t"
#endif
double core_clock_ghz() noexcept {
#ifdef RTDYNA_ADD1
    constexpr long kIterations = 10'000'000;  // 8 adds each: about 25 ms at 3 GHz
    double best = 0;
    for (int attempt = 0; attempt < 3; ++attempt) {
        uint64_t x = 0;
        const double c0 = thread_cpu_s();
        for (long i = 0; i < kIterations; ++i)
            asm volatile(RTDYNA_ADD1 RTDYNA_ADD1 RTDYNA_ADD1 RTDYNA_ADD1
                         RTDYNA_ADD1 RTDYNA_ADD1 RTDYNA_ADD1 RTDYNA_ADD1 : "+r"(x));
        const double s = thread_cpu_s() - c0;
        if (x == 8 * static_cast<uint64_t>(kIterations) && s > 0) best = std::max(best, 8e-9 * kIterations / s);
    }
    return best;
#undef RTDYNA_ADD1
#else
    return 0;
#endif
}
}  // namespace

void fill_random_model(Model& m, const Problem& p, const Environment& env, long n, uint64_t seed) {
    rt::Rng rng(seed);
    const long trial = std::max(1L, std::lround(p.trial_s / p.control_step_s));
    long added = 0;
    bool uniform = false;
    while (added < n) {
        StateVec s = env.start(rng);
        if (uniform) {
            for (int j = 0; j < p.state_dim; ++j) s[j] = rng.uniform(p.state_lo[j], p.state_hi[j]);
        } else {
            m.add_start_state(s);
        }
        uniform = !uniform;
        for (long k = 0; k < trial && added < n; ++k) {
            const int a = static_cast<int>(rng.below(static_cast<uint32_t>(p.action_count)));
            const Environment::Step st = env.step(s, a);
            m.add(Transition{s, a, st.s_next, st.r, st.terminal});
            ++added;
            if (st.terminal) break;
            s = st.s_next;
        }
    }
    m.publish();
}

namespace {

struct Split {
    double knn_us = 0, predict_us = 0, q_us = 0;
    // The tile coding of every action (TileCoder::features_all), ns per call: as the Q side runs
    // it, and in its portable version (TileIsa::portable).
    double tiles_ns = 0, tiles_portable_ns = 0;
    bool tiles_avx512 = false;
    KnnSearchSummary search;
};

// Times kNN alone, the whole prediction, and the whole planning step on the same queries.
template <int S, int A>
Split measure_split(Model& model, const Problem& p, WeightTable& table, uint64_t seed) {
    Split out;
    auto* lwr = dynamic_cast<LwrModel<S, A>*>(&model);
    if (!lwr) return out;
    out.search = lwr->search_summary();
    // Queries: the (s, a) of a planner's own trajectories (its distribution, not the data's).
    auto base = model.make_reader();
    auto* rd = dynamic_cast<typename LwrModel<S, A>::ReaderType*>(base.get());
    rd->refresh();
    rt::Rng rng(seed);
    const int nq = 20000;
    std::vector<StateVec> qs;
    std::vector<int> qa;
    qs.reserve(nq);
    qa.reserve(nq);
    StateVec s;
    bool have = false;
    int len = 0;
    const int trial = std::max(1, static_cast<int>(std::lround(p.trial_s / p.control_step_s)));
    while (static_cast<int>(qs.size()) < nq) {
        if (!have) {
            if (!rd->random_start_state(rng, s)) break;
            have = true;
            len = 0;
        }
        const int a = static_cast<int>(rng.below(static_cast<uint32_t>(p.action_count)));
        qs.push_back(s);
        qa.push_back(a);
        Prediction pr;
        if (rd->predict(s, a, Readout::stochastic, rng, pr) != PredictStatus::ok || pr.terminal || ++len >= trial) {
            have = false;
            continue;
        }
        s = pr.s_next;
    }
    if (qs.empty()) return out;
    uint32_t idx[64];
    float d2[64], q[16];
    double sink = 0;
    double t0 = thread_cpu_s();
    for (std::size_t i = 0; i < qs.size(); ++i) {
        rd->knn(qs[i], qa[i], idx, d2, q);
        sink += d2[0];
    }
    double t1 = thread_cpu_s();
    out.knn_us = 1e6 * (t1 - t0) / static_cast<double>(qs.size());
    t0 = thread_cpu_s();
    for (std::size_t i = 0; i < qs.size(); ++i) {
        rd->refresh();
        Prediction pr;
        rd->predict(qs[i], qa[i], Readout::stochastic, rng, pr);
        sink += pr.r;
    }
    t1 = thread_cpu_s();
    out.predict_us = 1e6 * (t1 - t0) / static_cast<double>(qs.size());
    // The Q side of a step on the same states: Q(s', ·) for the next action (features of every
    // action), ε-greedy, Q(s, a), and the SARSA(0) update of 16 weights.
    QFunction qf(p, table);
    t0 = thread_cpu_s();
    for (std::size_t i = 0; i < qs.size(); ++i) {
        double qv[kMaxActions];
        Features fv[kMaxActions];
        qf.values(qs[i], qv, fv);
        const int an = qf.epsilon_greedy(qv, p.epsilon, rng);
        const double v = qf.value(fv[qa[i]]);
        qf.update(fv[qa[i]], 1e-9 * (qv[an] - v));
        sink += v;
    }
    t1 = thread_cpu_s();
    out.q_us = 1e6 * (t1 - t0) / static_cast<double>(qs.size());
    // The tile coding both ways, alternated in short blocks so that the machine's drifting speed
    // reaches the two alike: their ratio is what the AVX-512 version saves.
    const TileCoder portable(p, table.size(), TileIsa::portable);
    out.tiles_avx512 = qf.coder().uses_avx512();
    double spent[2] = {0, 0};
    constexpr int kRounds = 10;
    for (int round = 0; round < kRounds; ++round)
        for (int way = 0; way < 2; ++way) {
            const TileCoder& coder = way == 0 ? qf.coder() : portable;
            t0 = thread_cpu_s();
            for (std::size_t i = 0; i < qs.size(); ++i) {
                Features fv[kMaxActions];
                coder.features_all(qs[i], fv);
                sink += fv[0].idx[0];
            }
            spent[way] += thread_cpu_s() - t0;
        }
    out.tiles_ns = 1e9 * spent[0] / (kRounds * static_cast<double>(qs.size()));
    out.tiles_portable_ns = 1e9 * spent[1] / (kRounds * static_cast<double>(qs.size()));
    if (sink == 12345.678) std::printf(" ");  // keep the loops
    return out;
}

Split split_for(Model& m, const Problem& p, WeightTable& t, uint64_t seed) {
    if (p.state_dim == 2 && p.action_dim == 1) return measure_split<2, 1>(m, p, t, seed);
    if (p.state_dim == 4 && p.action_dim == 2) return measure_split<4, 2>(m, p, t, seed);
    if (p.state_dim == 6 && p.action_dim == 1) return measure_split<6, 1>(m, p, t, seed);
    if (p.state_dim == 4 && p.action_dim == 1) return measure_split<4, 1>(m, p, t, seed);
    return {};
}

}  // namespace

int bench_planning_command(const BenchPlanningOptions& o) {
    const TaskEntry* task = find_task(o.task);
    if (!task) {
        std::fprintf(stderr, "learn bench-planning: unknown task '%s'\n", o.task.c_str());
        return 2;
    }
    if (o.model_size < 1 || o.model_size > 10000000) {
        std::fprintf(stderr, "learn bench-planning: --model-size must be in [1, 10^7]\n");
        return 2;
    }
    if (o.threads < 1 || o.threads > 32) {
        std::fprintf(stderr, "learn bench-planning: --threads must be in [1, 32]\n");
        return 2;
    }
    if (!(o.seconds > 0 && o.seconds <= 600)) {
        std::fprintf(stderr, "learn bench-planning: --seconds must be in (0, 600]\n");
        return 2;
    }
    if (!(o.eps >= 0)) {
        std::fprintf(stderr, "learn bench-planning: --knn-eps must be >= 0\n");
        return 2;
    }
    DynaConfig cfg;
    if (const std::string e = set_lwr_options(o.knn_distance, o.reward_fit, cfg.lwr, o.knn_search); !e.empty()) {
        std::fprintf(stderr, "learn bench-planning: %s\n", e.c_str());
        return 2;
    }
    const Problem& p = task->problem;
    cfg.lwr.capacity = static_cast<std::size_t>(o.model_size);
    cfg.lwr.eps = static_cast<float>(o.eps);
    cfg.lwr.leaf_size = static_cast<std::size_t>(o.leaf_size);  // >= 1: its option's check
    std::string why;
    auto model = make_lwr_model(p, cfg.lwr, &why);
    if (!model) {
        std::fprintf(stderr, "learn bench-planning: %s\n", why.c_str());
        return 2;
    }
    const auto tb = std::chrono::steady_clock::now();
    fill_random_model(*model, p, *task->env, o.model_size, o.seed);
    const double fill_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - tb).count();
    WeightTable table(std::size_t{1} << 22);

    if (o.steps > 0) {  // fixed work on one thread, for callgrind --toggle-collect=*Planner::step*
        Planner pl(p, table, *model, cfg, nullptr, nullptr, o.seed);
        long updates = 0;
        for (long i = 0; i < o.steps; ++i) updates += pl.step();
        std::printf("task %s model %ld steps %ld updates %ld\n", o.task.c_str(), o.model_size, o.steps, updates);
        return 0;
    }

    // Throughput: P free-running planners for o.seconds.
    std::vector<std::unique_ptr<Planner>> planners;
    for (int i = 0; i < o.threads; ++i)
        planners.push_back(std::make_unique<Planner>(p, table, *model, cfg, nullptr, nullptr, o.seed + 100 + i));
    std::atomic<bool> go{false}, stop{false};
    std::vector<double> cpu(static_cast<std::size_t>(o.threads), 0.0);
    std::vector<std::thread> th;
    for (int i = 0; i < o.threads; ++i)
        th.emplace_back([&, i] {
            while (!go.load(std::memory_order_acquire)) std::this_thread::yield();
            const double c0 = thread_cpu_s();
            Planner& pl = *planners[static_cast<std::size_t>(i)];
            while (!stop.load(std::memory_order_relaxed))
                for (int k = 0; k < 64; ++k) pl.step();
            cpu[static_cast<std::size_t>(i)] = thread_cpu_s() - c0;
        });
    const auto t0 = std::chrono::steady_clock::now();
    go.store(true, std::memory_order_release);
    std::this_thread::sleep_for(std::chrono::duration<double>(o.seconds));
    stop.store(true);
    for (auto& t : th) t.join();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    uint64_t steps = 0, updates = 0, unreliable = 0, failed = 0, episodes = 0;
    double cpu_total = 0;
    for (int i = 0; i < o.threads; ++i) {
        const PlannerCounters& c = planners[static_cast<std::size_t>(i)]->counters();
        steps += c.steps.load();
        updates += c.updates.load();
        unreliable += c.unreliable.load();
        failed += c.failed.load();
        episodes += c.episodes.load();
        cpu_total += cpu[static_cast<std::size_t>(i)];
    }
    const double ups = static_cast<double>(updates) / wall;
    const double ups_cpu = cpu_total > 0 ? static_cast<double>(updates) / cpu_total : 0;

    const Split sp = split_for(*model, p, table, o.seed + 7);
    const double regression_us = sp.predict_us - sp.knn_us;
    const double q_us = sp.q_us;
    const double step_us = sp.predict_us + sp.q_us;
    const double ghz = core_clock_ghz();
    std::printf("%-15s model %7ld  P=%d  %9.0f updates/s (wall)  %9.0f per CPU-s  | per step: kNN %.2f us, "
                "regression %.2f us, Q update %.2f us (total %.2f us) | episodes %llu, unreliable %llu, "
                "failed %llu | fill %.1f s\n",
                o.task.c_str(), o.model_size, o.threads, ups, ups_cpu, sp.knn_us, regression_us, q_us, step_us,
                static_cast<unsigned long long>(episodes), static_cast<unsigned long long>(unreliable),
                static_cast<unsigned long long>(failed), fill_s);
    const KnnSearchSummary& ks = sp.search;
    if (ks.trees > 0)
        std::printf("%-15s kNN search (%s): %d trees of %zu points on average, %d scanned whole; the probe walks "
                    "examined %.3f of the points (automatic scans above %.2f)\n",
                    "", o.knn_search.c_str(), ks.trees, ks.points / static_cast<std::size_t>(ks.trees), ks.scanned,
                    ks.walk_fraction, KdTree<2>::kScanFraction);
    std::printf("%-15s tile coding of every action (%s): %.0f ns per state; portable %.0f ns, %.2fx\n", "",
                sp.tiles_avx512 ? "AVX-512" : "portable", sp.tiles_ns, sp.tiles_portable_ns,
                sp.tiles_ns > 0 ? sp.tiles_portable_ns / sp.tiles_ns : 0.0);
    std::printf("%-15s core clock %.2f GHz (dependent adds per ns, this thread)\n", "", ghz);
    if (!o.json.empty()) {
        std::FILE* f = std::fopen(o.json.c_str(), "w");
        if (!f) {
            std::fprintf(stderr, "learn bench-planning: cannot write '%s'\n", o.json.c_str());
            return 1;
        }
        std::fprintf(f,
                     "{\"task\": \"%s\", \"model_size\": %ld, \"threads\": %d, \"updates_per_s\": %.1f, "
                     "\"updates_per_cpu_s\": %.1f, \"steps_per_s\": %.1f, \"knn_us\": %.4f, \"regression_us\": %.4f, "
                     "\"q_update_us\": %.4f, \"step_us\": %.4f, \"eps\": %g, \"neighbours\": %d, "
                     "\"unreliable_fraction\": %.5f, \"seconds\": %.2f, \"knn_search\": \"%s\", \"trees\": %d, "
                     "\"trees_scanned\": %d, \"walk_fraction\": %.4f, \"core_ghz\": %.3f, \"tiles_isa\": \"%s\", "
                     "\"tiles_ns\": %.2f, \"tiles_portable_ns\": %.2f}\n",
                     o.task.c_str(), o.model_size, o.threads, ups, ups_cpu, static_cast<double>(steps) / wall,
                     sp.knn_us, regression_us, q_us, step_us, o.eps, model->neighbours(),
                     steps ? static_cast<double>(unreliable) / static_cast<double>(steps) : 0.0, wall,
                     o.knn_search.c_str(), ks.trees, ks.scanned, ks.walk_fraction, ghz,
                     sp.tiles_avx512 ? "avx512" : "portable", sp.tiles_ns, sp.tiles_portable_ns);
        std::fclose(f);
    }
    return 0;
}

}  // namespace rtdyna::fw::learn

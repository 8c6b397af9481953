// Logger, summary and report of rtdyna.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

#include "firmware_host/common/logger.hpp"
#include "firmware_host/common/report.hpp"
#include "firmware_host/common/summary.hpp"
#include "rt/latency_histogram.hpp"

#include <CppUTest/TestHarness.h>

using namespace rtdyna;
using namespace rtdyna::fw;

namespace {

std::string temp_dir() {
    char d[] = "/tmp/rtdyna_log_XXXXXX";
    return mkdtemp(d) ? d : "/tmp";
}
std::string slurp(const std::string& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}
int lines(const std::string& s) {
    int n = 0;
    for (char c : s) n += c == '\n';
    return n;
}
LogRecord cycle(uint64_t i, uint32_t lat_ns) {
    LogRecord r;
    r.kind = LogRecord::Kind::Cycle;
    r.cycle.cycle = i;
    r.cycle.t_ns = static_cast<int64_t>(i) * 30'000'000;
    r.cycle.dim = 2;
    r.cycle.x[0] = 3.14f;
    r.cycle.action = 2;
    r.cycle.u[0] = 3.0f;
    r.cycle.reward = -49.0f;
    r.cycle.wake_latency_ns = lat_ns;
    return r;
}
LogRecord episode(uint32_t n, bool test, double ret, double t0) {
    LogRecord r;
    r.kind = LogRecord::Kind::Episode;
    r.episode.episode = n;
    r.episode.test = test;
    r.episode.ret = ret;
    r.episode.t_start_s = t0;
    r.episode.t_end_s = t0 + 3;
    r.episode.steps = 100;
    r.episode.planning_updates = 5000;
    return r;
}

// The progress lines a logger prints, caught in memory.
class ProgressText {
public:
    ProgressText() : f_(open_memstream(&buf_, &len_)) {}
    ~ProgressText() {
        if (f_) std::fclose(f_);
        std::free(buf_);
    }
    std::FILE* file() const { return f_; }
    // Once the logger has stopped.
    std::string text() {
        std::fclose(f_);
        f_ = nullptr;
        return std::string(buf_, len_);
    }

private:
    char* buf_ = nullptr;
    std::size_t len_ = 0;
    std::FILE* f_;
};

}  // namespace

TEST_GROUP(Logger) {
    std::string dir;
    void setup() override { dir = temp_dir(); }
    void teardown() override { (void)!std::system(("rm -rf '" + dir + "'").c_str()); }
};

TEST(Logger, writes_every_cycle_and_episode_to_csv) {
    {
        LoggerConfig c;
        c.dir = dir + "/sub/run";
        c.progress = nullptr;
        Logger log(c, {});
        STRCMP_EQUAL("", log.error().c_str());
        log.start();
        for (uint64_t i = 0; i < 300; ++i) {
            while (!log.push(cycle(i, 5000))) {
            }
        }
        log.push(episode(0, false, -1200, 0));
        log.push(episode(1, true, -900, 3));
        log.stop();
        LONGS_EQUAL(300, log.cycles_logged());
        LONGS_EQUAL(2, log.episodes().size());
    }
    const std::string cyc = slurp(dir + "/sub/run/cycles.csv");
    LONGS_EQUAL(301, lines(cyc));
    CHECK(cyc.find("wake_latency_us") != std::string::npos);
    CHECK(cyc.find(",-49,5.000,") != std::string::npos);
    const std::string eps = slurp(dir + "/sub/run/episodes.csv");
    LONGS_EQUAL(3, lines(eps));
    CHECK(eps.find("1,test,3.000000,6.000000,-900.000000,100,5000,50.000,timeout") != std::string::npos);
}

TEST(Logger, counts_records_dropped_by_a_full_ring_instead_of_blocking) {
    LoggerConfig c;
    c.dir = dir;
    c.progress = nullptr;
    Logger log(c, {});
    // No consumer running: the ring fills and the rest are dropped, never blocking.
    int pushed = 0;
    for (int i = 0; i < 5000; ++i) pushed += log.push(cycle(static_cast<uint64_t>(i), 1000));
    LONGS_EQUAL(LogRing::capacity(), pushed);
    LONGS_EQUAL(5000 - LogRing::capacity(), log.dropped());
    log.stop();
}

TEST(Logger, prints_a_progress_line_every_second) {
    LoggerConfig c;
    c.dir = dir;
    ProgressText progress;
    c.progress = progress.file();
    uint64_t updates = 0;
    Logger log(c, {[&] { return updates; }, [] { return uint64_t{2}; }});
    log.poll(0);
    for (uint64_t i = 0; i < 33; ++i) log.push(cycle(i, 40'000 + static_cast<uint32_t>(i)));
    log.push(episode(0, true, -850.5, 0));
    updates = 100000;
    log.poll(500'000'000);
    LONGS_EQUAL(0, log.progress_lines());
    log.poll(1'000'000'000);
    LONGS_EQUAL(1, log.progress_lines());
    log.stop();
    const std::string out = progress.text();
    CHECK_TEXT(out.find("last test -850.5") != std::string::npos, out.c_str());
    CHECK_TEXT(out.find("1e+05 updates/s") != std::string::npos, out.c_str());
    CHECK_TEXT(out.find("K 3030/step") != std::string::npos, out.c_str());
    CHECK_TEXT(out.find("p99 40 us") != std::string::npos, out.c_str());
    CHECK_TEXT(out.find("overruns 2") != std::string::npos, out.c_str());
}

TEST(Logger, a_cut_test_trial_is_not_the_last_test_and_no_progress_line_follows_the_stop) {
    LoggerConfig c;
    c.dir = dir;
    ProgressText progress;
    c.progress = progress.file();
    Logger log(c, {[] { return uint64_t{0}; }, [] { return uint64_t{0}; }});
    log.poll(0);
    for (uint64_t i = 0; i < 33; ++i) log.push(cycle(i, 40'000));
    log.push(episode(0, true, -850.5, 0));
    LogRecord faulted = episode(1, true, -120.0, 3);  // a test trial the watchdog cut short
    faulted.episode.end = EpisodeEnd::Fault;
    log.push(faulted);
    log.poll(1'000'000'000);
    LONGS_EQUAL(1, log.progress_lines());
    LogRecord cut = episode(2, true, -750.0, 6);  // the test trial the stop cut
    cut.episode.end = EpisodeEnd::Stopped;
    log.push(cut);
    LogRecord stop;
    stop.kind = LogRecord::Kind::Event;
    stop.event.kind = EventKind::Stop;
    stop.event.t_ns = 1'000'000'000;
    std::snprintf(stop.event.text, sizeof stop.event.text, "duration reached");
    log.push(stop);
    log.poll(2'000'000'000);
    log.poll(3'000'000'000);
    LONGS_EQUAL(1, log.progress_lines());
    log.stop();
    const std::string out = progress.text();
    CHECK_TEXT(out.find("last test -850.5") != std::string::npos, out.c_str());
    CHECK_TEXT(out.find("-120") == std::string::npos, out.c_str());
    CHECK_TEXT(out.find("stop: duration reached") != std::string::npos, out.c_str());
    CHECK_TEXT(out.find("episode 3") == std::string::npos, out.c_str());
}

TEST(Logger, names_a_log_folder_it_cannot_create) {
    LoggerConfig c;
    c.dir = "/proc/no/such/dir";
    c.progress = nullptr;
    Logger log(c, {});
    CHECK(log.error().find("/proc/no") != std::string::npos);
}

TEST_GROUP(Summary) {};

TEST(Summary, rise_is_the_first_of_three_passing_tests) {
    std::vector<EpisodeRecord> eps;
    const double r[] = {-1500, -900, -1100, -950, -900, -980, -800};
    for (int i = 0; i < 7; ++i) {
        EpisodeRecord e;
        e.test = 1;
        e.ret = r[i];
        e.t_start_s = 6.0 * i;
        eps.push_back(e);
        EpisodeRecord l;  // learning trials in between do not break a run
        l.ret = -2000;
        eps.push_back(l);
    }
    const auto rise = rise_from_episodes(eps, -1000);
    CHECK(rise.has_value());
    DOUBLES_EQUAL(18.0, *rise, 1e-9);
    CHECK_FALSE(rise_from_episodes(eps, -700).has_value());
    DOUBLES_EQUAL(-800, *final_test_return(eps), 0);
}

TEST(Summary, json_has_the_issue_keys_with_null_for_absent) {
    RunSummary s;
    s.lat_p99_us = 45;
    s.best_effort = true;
    const std::string j = summary_json(s);
    for (const char* k : {"\"rise_s\": null", "\"final_test_return\": null", "\"updates_per_s\": 0", "\"k_per_step\"",
                          "\"lat_p50_us\"", "\"lat_p99_us\": 45", "\"lat_max_us\"", "\"wake_to_cmd_p99_us\"",
                          "\"overruns\": 0", "\"rt_allocations\": 0", "\"rt_minor_faults\": 0", "\"best_effort\": true"})
        CHECK_TEXT(j.find(k) != std::string::npos, k);
    CHECK(j.front() == '{');
}

TEST(Summary, text_marks_best_effort_figures) {
    RunSummary s;
    s.best_effort = true;
    CHECK(summary_text(s).find("best-effort") != std::string::npos);
    s.best_effort = false;
    CHECK(summary_text(s).find("best-effort") == std::string::npos);
}

TEST_GROUP(Report) {
    std::string dir;
    void setup() override { dir = temp_dir(); }
    void teardown() override { (void)!std::system(("rm -rf '" + dir + "'").c_str()); }
};

TEST(Report, draws_the_learning_curve_and_latency_histogram) {
    {
        LoggerConfig c;
        c.dir = dir;
        c.progress = nullptr;
        Logger log(c, {});
        for (uint32_t i = 0; i < 20; ++i) log.push(episode(i, i % 2, -1500 + 40.0 * i, 3.0 * i));
        log.stop();
    }
    rt::LatencyHistogram h(1000);
    for (int i = 0; i < 1000; ++i) h.record_ns(20'000 + 37 * i);
    CHECK(h.write_histfile((dir + "/latency.hist").c_str()));
    std::ofstream(dir + "/summary.json") << "{\"threshold\": -1000}\n";
    const ReportResult r = make_report(dir);
    CHECK_TEXT(r.ok, r.message.c_str());
    struct stat st {};
    CHECK(stat((dir + "/learning_curve.png").c_str(), &st) == 0 && st.st_size > 1000);
    CHECK(stat((dir + "/latency_hist.png").c_str(), &st) == 0 && st.st_size > 1000);
    CHECK(slurp(dir + "/plots.gp").find("rise threshold") != std::string::npos);
}

TEST(Report, refuses_a_folder_without_logs) {
    const ReportResult r = make_report(dir);
    CHECK_FALSE(r.ok);
    CHECK(r.message.find("episodes.csv") != std::string::npos);
}

TEST(Report, names_a_missing_gnuplot) {
    std::ofstream(dir + "/episodes.csv") << "episode,kind\n";
    const ReportResult r = make_report(dir, "/no/such/gnuplot");
    CHECK_FALSE(r.ok);
    CHECK(r.message.find("gnuplot") != std::string::npos);
}

#include "firmware_host/common/report.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>
#include <sys/stat.h>
#include <sys/wait.h>
#include <spawn.h>
#include <unistd.h>

extern char** environ;

namespace rtdyna::fw {

namespace {

bool exists(const std::string& p) {
    struct stat st {};
    return ::stat(p.c_str(), &st) == 0 && st.st_size > 0;
}

// gnuplot's string quoting: single quotes, a quote doubled.
std::string gq(const std::string& s) {
    std::string o = "'";
    for (char c : s) {
        o += c;
        if (c == '\'') o += '\'';
    }
    return o + "'";
}

// The highest latency bucket with a sample, from a cyclictest histfile (-1: none).
long last_bucket(const std::string& path) {
    std::ifstream in(path);
    std::string line;
    long last = -1;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        long us = 0, n = 0;
        if (std::sscanf(line.c_str(), "%ld %ld", &us, &n) == 2 && n > 0) last = us;
    }
    return last;
}

bool find_threshold(const std::string& path, double& out) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string j = ss.str();
    const std::string key = "\"threshold\": ";
    const auto at = j.find(key);
    if (at == std::string::npos) return false;
    return std::sscanf(j.c_str() + at + key.size(), "%lf", &out) == 1;
}

int run(const std::string& prog, const std::string& script) {
    pid_t pid;
    const char* argv[] = {prog.c_str(), script.c_str(), nullptr};
    if (posix_spawnp(&pid, prog.c_str(), nullptr, nullptr, const_cast<char* const*>(argv), environ) != 0) return -1;
    int status = 0;
    if (waitpid(pid, &status, 0) < 0) return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

ReportResult make_report(const std::string& dir, const std::string& gnuplot) {
    ReportResult r;
    const std::string eps = dir + "/episodes.csv", hist = dir + "/latency.hist";
    const bool have_eps = exists(eps), have_hist = exists(hist);
    if (!have_eps && !have_hist) {
        r.message = "report: " + dir + " has neither episodes.csv nor latency.hist (not an rtdyna log folder?)";
        r.not_a_log_folder = true;
        return r;
    }
    std::ostringstream gp;
    gp << "# rtdyna report: gnuplot " << gq(dir + "/plots.gp") << "\n"
       << "set terminal pngcairo size 1000,600 noenhanced\nset datafile separator ','\nset grid\n";
    std::string plots;
    if (have_eps) {
        const std::string png = dir + "/learning_curve.png";
        gp << "set output " << gq(png) << "\n"
           << "set title 'rtdyna learning curve: " << dir << "'\nset xlabel 'time (s)'\nset ylabel 'return'\n"
           << "set key bottom right\n";
        double thr;
        const bool have_thr = find_threshold(dir + "/summary.json", thr);
        gp << "plot " << gq(eps) << " skip 1 using 4:(strcol(2) eq 'learn' ? $5 : 1/0) with points pt 7 ps 0.4 lc rgb '#a0a0a0' title 'learning trials', \\\n"
           << "     " << gq(eps) << " skip 1 using 4:(strcol(2) eq 'test' ? $5 : 1/0) with linespoints pt 7 ps 0.6 lw 2 lc rgb '#1060c0' title 'test trials (epsilon = 0)'";
        if (have_thr) gp << ", \\\n     " << thr << " with lines dt 2 lc rgb '#c03030' title 'rise threshold'";
        gp << "\nunset output\n";
        plots = png;
    }
    if (have_hist) {
        const std::string png = dir + "/latency_hist.png";
        const long last = last_bucket(hist);
        gp << "set datafile separator whitespace\nset output " << gq(png) << "\n"
           << "set title 'control loop wake-up latency: " << dir << "'\nset xlabel 'latency (us, 1 us buckets)'\n"
           << "set ylabel 'cycles'\nset logscale y\nset key off\nset style fill solid 0.8\n"
           << "set xrange [0:" << (last > 0 ? last + 5 : 100) << "]\n"
           << "plot " << gq(hist) << " using 1:($2 > 0 ? $2 : 1/0) with boxes lc rgb '#1060c0'\nunset output\n";
        plots += (plots.empty() ? "" : ", ") + png;
    }
    const std::string script = dir + "/plots.gp";
    {
        std::ofstream out(script);
        out << gp.str();
        if (!out) {
            r.message = "report: cannot write " + script;
            return r;
        }
    }
    const int rc = run(gnuplot, script);
    if (rc != 0) {
        r.message = rc < 0 ? "report: cannot run " + gnuplot + " (install gnuplot-nox)"
                           : "report: gnuplot failed on " + script + " (exit " + std::to_string(rc) + ")";
        return r;
    }
    r.ok = true;
    r.plots = plots;
    r.message = "report: wrote " + plots;
    return r;
}

}  // namespace rtdyna::fw

// The checkpoint: round trip, every refusal case, and atomicity under SIGKILL.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <string>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <vector>

#include "firmware_host/common/checkpoint.hpp"

#include <CppUTest/TestHarness.h>

using namespace rtdyna;
using namespace rtdyna::fw;

namespace {

Checkpoint sample(std::size_t table, float fill, std::size_t transitions) {
    Checkpoint c;
    c.meta.board = "pendulum";
    c.meta.task = "pendulum";
    c.meta.algo = "dyna";
    c.meta.table_size = table;
    c.meta.state_dim = 2;
    c.meta.action_count = 3;
    c.meta.episodes = 17;
    c.meta.cycles = 1700;
    c.meta.elapsed_s = 51.0;
    c.meta.last_test_return = -812.5;
    c.meta.seed = 99;
    c.weights.assign(table, fill);
    for (std::size_t i = 0; i < table; i += 7) c.weights[i] = static_cast<float>(i) * 0.5f;
    for (std::size_t i = 0; i < transitions; ++i) {
        learner::Transition t;
        t.s = {0.1 * static_cast<double>(i), -1.0};
        t.a = static_cast<int>(i % 3);
        t.s_next = {0.2, 3.0};
        t.r = -static_cast<double>(i);
        t.terminal = i % 5 == 0;
        c.transitions.push_back(t);
    }
    c.starts.push_back({3.14159, 0.0});
    rt::Rng a(1), b(2);
    b.next();
    c.rngs = {a.state(), b.state()};
    return c;
}

std::string temp_dir() {
    char d[] = "/tmp/rtdyna_ck_XXXXXX";
    return mkdtemp(d) ? d : "/tmp";
}

std::vector<uint8_t> slurp(const std::string& p) {
    std::vector<uint8_t> v;
    FILE* f = std::fopen(p.c_str(), "rb");
    if (!f) return v;
    int c;
    while ((c = std::fgetc(f)) != EOF) v.push_back(static_cast<uint8_t>(c));
    std::fclose(f);
    return v;
}

void spit(const std::string& p, const std::vector<uint8_t>& v) {
    FILE* f = std::fopen(p.c_str(), "wb");
    if (!f) return;
    std::fwrite(v.data(), 1, v.size(), f);
    std::fclose(f);
}

void rm_rf(const std::string& d) { (void)!std::system(("rm -rf '" + d + "'").c_str()); }

}  // namespace

TEST_GROUP(Checkpoint) {
    std::string dir;
    void setup() override { dir = temp_dir(); }
    void teardown() override { rm_rf(dir); }
};

TEST(Checkpoint, crc32_matches_the_standard_check_value) {
    // The CRC-32/ISO-HDLC check value of "123456789".
    UNSIGNED_LONGS_EQUAL(0xCBF43926u, crc32("123456789", 9));
}

TEST(Checkpoint, round_trips_every_field) {
    const Checkpoint c = sample(4096, 0.25f, 100);
    const std::string p = dir + "/ck.bin";
    CHECK(write_checkpoint(p, c).ok());
    Checkpoint r;
    const auto res = read_checkpoint(p, r);
    CHECK_TEXT(res.ok(), res.message.c_str());
    STRCMP_EQUAL("pendulum", r.meta.board.c_str());
    STRCMP_EQUAL("dyna", r.meta.algo.c_str());
    UNSIGNED_LONGS_EQUAL(4096, r.meta.table_size);
    UNSIGNED_LONGS_EQUAL(17, r.meta.episodes);
    DOUBLES_EQUAL(-812.5, r.meta.last_test_return, 0);
    UNSIGNED_LONGS_EQUAL(99, r.meta.seed);
    CHECK(r.weights == c.weights);
    LONGS_EQUAL(100, r.transitions.size());
    for (std::size_t i = 0; i < 100; ++i) {
        CHECK(r.transitions[i].s == c.transitions[i].s);
        CHECK(r.transitions[i].s_next == c.transitions[i].s_next);
        LONGS_EQUAL(c.transitions[i].a, r.transitions[i].a);
        DOUBLES_EQUAL(c.transitions[i].r, r.transitions[i].r, 0);
        CHECK(c.transitions[i].terminal == r.transitions[i].terminal);
    }
    LONGS_EQUAL(1, r.starts.size());
    LONGS_EQUAL(2, r.rngs.size());
    rt::Rng x(0), y(0);
    x.set_state(c.rngs[1]);
    y.set_state(r.rngs[1]);
    CHECK(x.next() == y.next());
    // No temp file left behind.
    struct stat st {};
    CHECK(stat((p + ".tmp").c_str(), &st) != 0);
}

TEST(Checkpoint, refuses_a_missing_file_by_name) {
    Checkpoint r;
    const auto res = read_checkpoint(dir + "/none.bin", r);
    CHECK(res.error == CheckpointError::NotFound);
}

TEST(Checkpoint, refuses_a_truncated_file_at_every_length) {
    const std::string p = dir + "/ck.bin";
    CHECK(write_checkpoint(p, sample(256, 1.0f, 10)).ok());
    const auto full = slurp(p);
    // Every cut is refused; never accepted, never a crash.
    for (std::size_t n = 0; n < full.size(); n += 1 + n / 16) {
        const std::vector<uint8_t> cut(full.begin(), full.begin() + static_cast<long>(n));
        Checkpoint r;
        const auto res = decode_checkpoint(cut.data(), cut.size(), r, "cut");
        CHECK_FALSE(res.ok());
        if (n >= 24) CHECK_TEXT(res.error == CheckpointError::Truncated, res.message.c_str());
    }
}

TEST(Checkpoint, refuses_a_flipped_bit_by_its_checksum) {
    const std::string p = dir + "/ck.bin";
    CHECK(write_checkpoint(p, sample(256, 1.0f, 10)).ok());
    auto bytes = slurp(p);
    bytes[bytes.size() / 2] ^= 0x10;
    spit(p, bytes);
    Checkpoint r;
    const auto res = read_checkpoint(p, r);
    CHECK(res.error == CheckpointError::ChecksumMismatch);
    CHECK(res.message.find(p) != std::string::npos);
    // Refusal never touches the file.
    CHECK(slurp(p) == bytes);
}

TEST(Checkpoint, refuses_a_file_that_is_not_a_checkpoint) {
    const std::string p = dir + "/x.toml";
    spit(p, std::vector<uint8_t>(100, 'x'));
    Checkpoint r;
    CHECK(read_checkpoint(p, r).error == CheckpointError::NotACheckpoint);
}

TEST(Checkpoint, refuses_another_format_version) {
    auto bytes = encode_checkpoint(sample(64, 0.0f, 1));
    bytes[8] = 7;  // version field
    Checkpoint r;
    CHECK(decode_checkpoint(bytes.data(), bytes.size(), r, "v7").error == CheckpointError::UnsupportedVersion);
}

TEST(Checkpoint, refuses_trailing_bytes) {
    auto bytes = encode_checkpoint(sample(64, 0.0f, 1));
    bytes.push_back(0);
    Checkpoint r;
    CHECK(decode_checkpoint(bytes.data(), bytes.size(), r, "long").error == CheckpointError::Malformed);
}

TEST(Checkpoint, refuses_inconsistent_sections_even_with_a_valid_checksum) {
    auto bytes = encode_checkpoint(sample(64, 0.0f, 3));
    // META's table_size (after header 24 + section header 16 + 3 names of 32) says 65.
    const std::size_t at = 24 + 16 + 96;
    uint64_t wrong = 65;
    std::memcpy(&bytes[at], &wrong, 8);
    const uint32_t crc = crc32(bytes.data(), bytes.size() - 4);
    std::memcpy(&bytes[bytes.size() - 4], &crc, 4);
    Checkpoint r;
    const auto res = decode_checkpoint(bytes.data(), bytes.size(), r, "meta");
    CHECK_TEXT(res.error == CheckpointError::Malformed, res.message.c_str());
}

TEST(Checkpoint, refuses_a_name_that_fills_its_field_without_a_terminating_nul) {
    auto bytes = encode_checkpoint(sample(64, 0.0f, 3));
    // The task's 32-byte field (after header 24 + section header 16 + the board's 32), all 't':
    // a 32-byte name that no writer of ours makes (31 at most, then NUL).
    std::memset(&bytes[24 + 16 + 32], 't', 32);
    const uint32_t crc = crc32(bytes.data(), bytes.size() - 4);
    std::memcpy(&bytes[bytes.size() - 4], &crc, 4);
    Checkpoint r;
    const auto res = decode_checkpoint(bytes.data(), bytes.size(), r, "names");
    CHECK_TEXT(res.error == CheckpointError::Malformed, res.message.c_str());
    CHECK_TEXT(res.message.find("NUL") != std::string::npos, res.message.c_str());
}

TEST(Checkpoint, refuses_another_board_table_or_dimension) {
    const Checkpoint c = sample(64, 0.0f, 1);
    CheckpointMeta want = c.meta;
    CHECK(check_compatible(c.meta, want, "ck").ok());
    want.board = "twolink";
    CHECK(check_compatible(c.meta, want, "ck").error == CheckpointError::BoardMismatch);
    want = c.meta;
    want.task = "pendulum-real";
    CHECK(check_compatible(c.meta, want, "ck").error == CheckpointError::TaskMismatch);
    want = c.meta;
    want.table_size = 128;
    const auto res = check_compatible(c.meta, want, "ck");
    CHECK(res.error == CheckpointError::TableSizeMismatch);
    CHECK(res.message.find("64") != std::string::npos);
    want = c.meta;
    want.action_count = 9;
    CHECK(check_compatible(c.meta, want, "ck").error == CheckpointError::DimensionMismatch);
}

TEST(Checkpoint, refuses_a_name_too_long_to_store) {
    Checkpoint c = sample(64, 0.0f, 1);
    c.meta.board = std::string(40, 'b');
    CHECK(write_checkpoint(dir + "/ck.bin", c).error == CheckpointError::NameTooLong);
}

TEST(Checkpoint, a_kill_at_any_moment_leaves_a_complete_checkpoint) {
    const std::string p = dir + "/ck.bin";
    CHECK(write_checkpoint(p, sample(1 << 16, 1.0f, 10)).ok());
    // A child rewrites the checkpoint as fast as it can, alternating two contents of different
    // sizes; it is killed at varying moments. Whatever moment: the file reads back whole.
    for (int round = 0; round < 8; ++round) {
        const pid_t pid = fork();
        if (pid == 0) {
            const Checkpoint a = sample(1 << 16, 2.0f, 1000);
            const Checkpoint b = sample(1 << 18, 3.0f, 10);
            for (int i = 0;; ++i) write_checkpoint(p, i % 2 ? a : b);
        }
        CHECK(pid > 0);
        const timespec ts{0, 3'000'000L + 2'500'000L * round};
        nanosleep(&ts, nullptr);
        kill(pid, SIGKILL);
        int status = 0;
        waitpid(pid, &status, 0);
        Checkpoint r;
        const auto res = read_checkpoint(p, r);
        CHECK_TEXT(res.ok(), res.message.c_str());
        CHECK(r.weights.size() == (1u << 16) || r.weights.size() == (1u << 18));
        const float first = r.weights[1];
        CHECK(first == 1.0f || first == 2.0f || first == 3.0f);
    }
}

// --- LLFQI: the TARGETS section (format version 2) ---

namespace {

Checkpoint llfqi_sample(std::size_t transitions) {
    Checkpoint c = sample(0, 0.0f, transitions);  // LLFQI stores no weight table
    c.meta.algo = "llfqi";
    c.targets.emplace();
    for (std::size_t i = 0; i < transitions; ++i) c.targets->push_back(-0.5f * static_cast<float>(i) - 1.0f);
    c.rngs.resize(1);
    return c;
}

uint32_t version_of(const std::vector<uint8_t>& bytes) {
    uint32_t v = 0;
    std::memcpy(&v, &bytes[8], 4);
    return v;
}

void reseal(std::vector<uint8_t>& bytes) {
    const uint32_t crc = crc32(bytes.data(), bytes.size() - 4);
    std::memcpy(&bytes[bytes.size() - 4], &crc, 4);
}

// TARGETS is the last section: its u64 count sits before count floats and the CRC.
std::size_t targets_count_at(const std::vector<uint8_t>& bytes, std::size_t count) {
    return bytes.size() - 4 - 4 * count - 8;
}

}  // namespace

TEST(Checkpoint, round_trips_llfqi_targets_in_a_version_2_file) {
    const Checkpoint c = llfqi_sample(50);
    const std::string p = dir + "/ck.bin";
    const auto w = write_checkpoint(p, c);
    CHECK_TEXT(w.ok(), w.message.c_str());
    LONGS_EQUAL(2, version_of(slurp(p)));
    Checkpoint r;
    const auto res = read_checkpoint(p, r);
    CHECK_TEXT(res.ok(), res.message.c_str());
    STRCMP_EQUAL("llfqi", r.meta.algo.c_str());
    LONGS_EQUAL(0, r.weights.size());
    LONGS_EQUAL(50, r.transitions.size());
    CHECK(r.targets.has_value());
    CHECK(*r.targets == *c.targets);
    for (std::size_t i = 0; i < 50; ++i) CHECK(r.transitions[i].s == c.transitions[i].s);
}

TEST(Checkpoint, a_file_without_targets_is_still_version_1_and_reads_without_them) {
    // What every earlier program wrote and reads: DYNA checkpoints keep that format.
    const auto bytes = encode_checkpoint(sample(64, 0.5f, 5));
    LONGS_EQUAL(1, version_of(bytes));
    Checkpoint r;
    const auto res = decode_checkpoint(bytes.data(), bytes.size(), r, "v1");
    CHECK_TEXT(res.ok(), res.message.c_str());
    CHECK_FALSE(r.targets.has_value());
    LONGS_EQUAL(5, r.transitions.size());
}

TEST(Checkpoint, refuses_a_targets_count_that_differs_from_the_transitions_by_name) {
    // One target too few, with a valid checksum (the encoder does not check; the writer does).
    Checkpoint c = llfqi_sample(20);
    c.targets->pop_back();
    const auto bytes = encode_checkpoint(c);
    Checkpoint r;
    const auto res = decode_checkpoint(bytes.data(), bytes.size(), r, "short");
    CHECK_TEXT(res.error == CheckpointError::TargetsMismatch, res.message.c_str());
    CHECK(res.message.find("19 targets for 20 transitions") != std::string::npos);
    CHECK(write_checkpoint(dir + "/ck.bin", c).error == CheckpointError::TargetsMismatch);
    struct stat st {};
    CHECK(stat((dir + "/ck.bin").c_str(), &st) != 0);  // nothing written
}

TEST(Checkpoint, refuses_a_targets_section_whose_count_does_not_match_its_length) {
    auto bytes = encode_checkpoint(llfqi_sample(20));
    const std::size_t at = targets_count_at(bytes, 20);
    for (uint64_t wrong : {uint64_t{21}, uint64_t{19}, ~uint64_t{0}, uint64_t{1} << 62}) {
        auto b = bytes;
        std::memcpy(&b[at], &wrong, 8);
        reseal(b);
        Checkpoint r;
        const auto res = decode_checkpoint(b.data(), b.size(), r, "count");
        CHECK_TEXT(res.error == CheckpointError::TargetsMismatch, res.message.c_str());
    }
}

TEST(Checkpoint, refuses_a_truncated_llfqi_file_at_every_length) {
    const auto full = encode_checkpoint(llfqi_sample(10));
    for (std::size_t n = 0; n < full.size(); ++n) {
        const std::vector<uint8_t> cut(full.begin(), full.begin() + static_cast<long>(n));
        Checkpoint r;
        const auto res = decode_checkpoint(cut.data(), cut.size(), r, "cut");
        CHECK_FALSE(res.ok());
        if (n >= 24) CHECK_TEXT(res.error == CheckpointError::Truncated, res.message.c_str());
    }
}

TEST(Checkpoint, refuses_a_non_finite_target_and_an_llfqi_file_without_targets) {
    Checkpoint c = llfqi_sample(5);
    (*c.targets)[3] = std::nanf("");
    auto bytes = encode_checkpoint(c);
    Checkpoint r;
    auto res = decode_checkpoint(bytes.data(), bytes.size(), r, "nan");
    CHECK_TEXT(res.error == CheckpointError::Malformed, res.message.c_str());

    c = llfqi_sample(5);
    c.targets.reset();
    bytes = encode_checkpoint(c);
    res = decode_checkpoint(bytes.data(), bytes.size(), r, "none");
    CHECK_TEXT(res.error == CheckpointError::TargetsMismatch, res.message.c_str());
}

TEST(Checkpoint, a_version_1_file_cannot_hold_a_targets_section) {
    auto bytes = encode_checkpoint(llfqi_sample(5));
    bytes[8] = 1;
    reseal(bytes);
    Checkpoint r;
    const auto res = decode_checkpoint(bytes.data(), bytes.size(), r, "v1+targets");
    CHECK_TEXT(res.error == CheckpointError::Malformed, res.message.c_str());
}

TEST(Checkpoint, refuses_an_llfqi_checkpoint_for_a_weight_table_run_and_the_reverse) {
    const CheckpointMeta llfqi = llfqi_sample(1).meta;
    CheckpointMeta dyna = sample(0, 0.0f, 1).meta;  // same table size (0): only algo differs
    auto res = check_compatible(dyna, llfqi, "ck");
    CHECK_TEXT(res.error == CheckpointError::AlgoMismatch, res.message.c_str());
    CHECK(res.message.find("'dyna'") != std::string::npos);
    CHECK(check_compatible(llfqi, dyna, "ck").error == CheckpointError::AlgoMismatch);
    CHECK(check_compatible(llfqi, llfqi, "ck").ok());
    // SARSA and DYNA share the weight table: still interchangeable.
    CheckpointMeta sarsa = dyna;
    sarsa.algo = "sarsa";
    CHECK(check_compatible(dyna, sarsa, "ck").ok());
}

// Checkpoint encoding, decoding and the atomic write. Every length read from the file is checked
// against the bytes that remain before it is used, so a damaged file gives a named error, never
// an out-of-bounds read or a huge allocation.
#include "firmware_host/common/checkpoint.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace rtdyna::fw {

static_assert(std::endian::native == std::endian::little, "the checkpoint format is little-endian");

const char* to_string(CheckpointError e) noexcept {
    switch (e) {
        case CheckpointError::None: return "None";
        case CheckpointError::NotFound: return "NotFound";
        case CheckpointError::Io: return "Io";
        case CheckpointError::Truncated: return "Truncated";
        case CheckpointError::NotACheckpoint: return "NotACheckpoint";
        case CheckpointError::UnsupportedVersion: return "UnsupportedVersion";
        case CheckpointError::ChecksumMismatch: return "ChecksumMismatch";
        case CheckpointError::Malformed: return "Malformed";
        case CheckpointError::BoardMismatch: return "BoardMismatch";
        case CheckpointError::TaskMismatch: return "TaskMismatch";
        case CheckpointError::TableSizeMismatch: return "TableSizeMismatch";
        case CheckpointError::DimensionMismatch: return "DimensionMismatch";
        case CheckpointError::NameTooLong: return "NameTooLong";
        case CheckpointError::TargetsMismatch: return "TargetsMismatch";
        case CheckpointError::AlgoMismatch: return "AlgoMismatch";
    }
    return "?";
}

namespace {

constexpr char kMagic[8] = {'R', 'T', 'D', 'Y', 'N', 'A', 'C', 'K'};
constexpr std::size_t kHeaderSize = 8 + 4 + 4 + 8;
constexpr std::size_t kNameField = kCheckpointNameMax + 1;
enum Tag : uint32_t { kMeta = 1, kWeights = 2, kTransitions = 3, kStarts = 4, kRngs = 5, kTargets = 6 };
constexpr std::size_t kTransitionBytes = 8 * learner::kMaxStateDim * 2 + 4 + 4 + 8;
constexpr std::size_t kStateBytes = 8 * learner::kMaxStateDim;

std::array<uint32_t, 256> make_crc_table() noexcept {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
        uint32_t c = i;
        for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        t[i] = c;
    }
    return t;
}

class Writer {
public:
    std::vector<uint8_t> buf;
    template <typename T>
    void put(const T& v) {
        const auto* p = reinterpret_cast<const uint8_t*>(&v);
        buf.insert(buf.end(), p, p + sizeof(T));
    }
    void put_name(const std::string& s) {
        char field[kNameField] = {};
        std::memcpy(field, s.data(), std::min(s.size(), kCheckpointNameMax));
        buf.insert(buf.end(), field, field + kNameField);
    }
    std::size_t begin_section(uint32_t tag) {
        put(tag);
        put(uint32_t{0});
        const std::size_t at = buf.size();
        put(uint64_t{0});
        return at;
    }
    void end_section(std::size_t at) {
        const uint64_t len = buf.size() - at - 8;
        std::memcpy(&buf[at], &len, 8);
    }
};

class Reader {
public:
    Reader(const uint8_t* p, std::size_t n) : p_(p), n_(n) {}
    template <typename T>
    bool get(T& v) {
        if (n_ - at_ < sizeof(T)) return false;
        std::memcpy(&v, p_ + at_, sizeof(T));
        at_ += sizeof(T);
        return true;
    }
    bool get_name(std::string& s) {
        if (n_ - at_ < kNameField) return false;
        const char* c = reinterpret_cast<const char*>(p_ + at_);
        s.assign(c, strnlen(c, kNameField));
        at_ += kNameField;
        return true;
    }
    std::size_t left() const { return n_ - at_; }
    void skip(std::size_t k) { at_ += std::min(k, left()); }
    bool done() const { return at_ == n_; }

private:
    const uint8_t* p_;
    std::size_t n_;
    std::size_t at_ = 0;
};

CheckpointResult fail(CheckpointError e, const std::string& source, const std::string& what) {
    return {e, std::string("checkpoint ") + source + ": " + to_string(e) + ": " + what};
}

std::string errno_text() { return std::strerror(errno); }

bool write_all(int fd, const uint8_t* p, std::size_t n) {
    while (n > 0) {
        const ssize_t w = ::write(fd, p, n);
        if (w < 0) {
            if (errno == EINTR) continue;
            return false;
        }
        p += w;
        n -= static_cast<std::size_t>(w);
    }
    return true;
}

}  // namespace

uint32_t crc32(const void* data, std::size_t n, uint32_t crc) noexcept {
    static const std::array<uint32_t, 256> table = make_crc_table();
    const auto* p = static_cast<const uint8_t*>(data);
    crc = ~crc;
    for (std::size_t i = 0; i < n; ++i) crc = table[(crc ^ p[i]) & 0xFFu] ^ (crc >> 8);
    return ~crc;
}

std::vector<uint8_t> encode_checkpoint(const Checkpoint& c) {
    Writer w;
    w.buf.reserve(kHeaderSize + 512 + c.weights.size() * 4 + c.transitions.size() * kTransitionBytes +
                  c.starts.size() * kStateBytes + c.rngs.size() * 32 + (c.targets ? 24 + c.targets->size() * 4 : 0) + 4);
    // resize + memcpy rather than insert(): GCC 12 under -fsanitize=thread sees a false
    // -Wstringop-overflow in vector::insert of a range into the reserved buffer.
    w.buf.resize(8);
    std::memcpy(w.buf.data(), kMagic, 8);
    // The oldest version that holds the contents (see checkpoint.hpp): 1 unless there are targets.
    w.put(c.targets ? kCheckpointVersion : kCheckpointMinVersion);
    w.put(uint32_t{0});
    w.put(uint64_t{0});  // total size, patched below

    std::size_t s = w.begin_section(kMeta);
    const CheckpointMeta& m = c.meta;
    w.put_name(m.board);
    w.put_name(m.task);
    w.put_name(m.algo);
    w.put(m.table_size);
    w.put(m.state_dim);
    w.put(m.action_count);
    w.put(m.episodes);
    w.put(m.test_trials);
    w.put(m.cycles);
    w.put(m.planning_updates);
    w.put(m.elapsed_s);
    w.put(m.last_test_return);
    w.put(m.rise_s);
    w.put(m.seed);
    w.put(m.written_unix_s);
    w.end_section(s);

    s = w.begin_section(kWeights);
    const auto* wp = reinterpret_cast<const uint8_t*>(c.weights.data());
    w.buf.insert(w.buf.end(), wp, wp + c.weights.size() * sizeof(float));
    w.end_section(s);

    s = w.begin_section(kTransitions);
    w.put(static_cast<uint64_t>(c.transitions.size()));
    for (const auto& t : c.transitions) {
        for (double v : t.s) w.put(v);
        w.put(static_cast<int32_t>(t.a));
        w.put(static_cast<uint32_t>(t.terminal ? 1 : 0));
        for (double v : t.s_next) w.put(v);
        w.put(t.r);
    }
    w.end_section(s);

    s = w.begin_section(kStarts);
    w.put(static_cast<uint64_t>(c.starts.size()));
    for (const auto& st : c.starts)
        for (double v : st) w.put(v);
    w.end_section(s);

    s = w.begin_section(kRngs);
    w.put(static_cast<uint64_t>(c.rngs.size()));
    for (const auto& r : c.rngs)
        for (uint64_t v : r.s) w.put(v);
    w.end_section(s);

    if (c.targets) {
        s = w.begin_section(kTargets);
        w.put(static_cast<uint64_t>(c.targets->size()));
        for (float v : *c.targets) w.put(v);
        w.end_section(s);
    }

    const uint64_t total = w.buf.size() + 4;
    std::memcpy(&w.buf[16], &total, 8);
    const uint32_t crc = crc32(w.buf.data(), w.buf.size());
    w.put(crc);
    return std::move(w.buf);
}

CheckpointResult decode_checkpoint(const uint8_t* data, std::size_t n, Checkpoint& out, const std::string& src) {
    if (n < kHeaderSize + 4) {
        if (n >= 8 && std::memcmp(data, kMagic, 8) != 0) return fail(CheckpointError::NotACheckpoint, src, "no RTDYNACK magic");
        return fail(CheckpointError::Truncated, src, std::to_string(n) + " bytes, shorter than a header");
    }
    if (std::memcmp(data, kMagic, 8) != 0) return fail(CheckpointError::NotACheckpoint, src, "no RTDYNACK magic");
    uint32_t version;
    uint64_t total;
    std::memcpy(&version, data + 8, 4);
    std::memcpy(&total, data + 16, 8);
    if (version < kCheckpointMinVersion || version > kCheckpointVersion)
        return fail(CheckpointError::UnsupportedVersion, src,
                    "format version " + std::to_string(version) + ", this program reads " +
                        std::to_string(kCheckpointMinVersion) + " to " + std::to_string(kCheckpointVersion));
    if (n < total)
        return fail(CheckpointError::Truncated, src,
                    std::to_string(n) + " bytes, the header says " + std::to_string(total));
    if (n > total)
        return fail(CheckpointError::Malformed, src,
                    std::to_string(n - total) + " bytes after the end the header gives (" + std::to_string(total) + ")");
    uint32_t stored;
    std::memcpy(&stored, data + n - 4, 4);
    const uint32_t actual = crc32(data, n - 4);
    if (stored != actual) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "CRC-32 %08x, the file says %08x", actual, stored);
        return fail(CheckpointError::ChecksumMismatch, src, buf);
    }

    Checkpoint c;
    bool have_meta = false, have_weights = false;
    Reader body(data + kHeaderSize, n - kHeaderSize - 4);
    while (!body.done()) {
        uint32_t tag, zero;
        uint64_t len;
        if (!body.get(tag) || !body.get(zero) || !body.get(len) || len > body.left())
            return fail(CheckpointError::Malformed, src, "a section header runs past the end");
        // A sub-reader over exactly this section; the body reader moves past it.
        const std::size_t offset = (n - kHeaderSize - 4) - body.left();
        Reader r(data + kHeaderSize + offset, static_cast<std::size_t>(len));
        body.skip(static_cast<std::size_t>(len));
        const auto bad = [&](const char* what) {
            return fail(CheckpointError::Malformed, src, std::string("section ") + std::to_string(tag) + ": " + what);
        };
        switch (tag) {
            case kMeta: {
                CheckpointMeta& m = c.meta;
                if (!r.get_name(m.board) || !r.get_name(m.task) || !r.get_name(m.algo) || !r.get(m.table_size) ||
                    !r.get(m.state_dim) || !r.get(m.action_count) || !r.get(m.episodes) || !r.get(m.test_trials) ||
                    !r.get(m.cycles) || !r.get(m.planning_updates) || !r.get(m.elapsed_s) ||
                    !r.get(m.last_test_return) || !r.get(m.rise_s) || !r.get(m.seed) || !r.get(m.written_unix_s) ||
                    !r.done())
                    return bad("metadata has the wrong length");
                if (m.state_dim > learner::kMaxStateDim || m.action_count > learner::kMaxActions)
                    return bad("metadata dimensions out of range");
                // put_name always ends a name with a NUL: a full field was not written by us.
                for (const std::string* name : {&m.board, &m.task, &m.algo})
                    if (name->size() > kCheckpointNameMax) return bad("a name without its terminating NUL");
                have_meta = true;
                break;
            }
            case kWeights: {
                if (len % sizeof(float) != 0) return bad("weights are not whole floats");
                c.weights.resize(len / sizeof(float));
                // An empty section (a checkpoint without weights: LLFQI's) leaves data() null.
                if (len > 0) std::memcpy(c.weights.data(), data + kHeaderSize + offset, len);
                have_weights = true;
                break;
            }
            case kTransitions: {
                uint64_t count;
                if (!r.get(count) || count > r.left() / kTransitionBytes || count * kTransitionBytes != r.left())
                    return bad("transition count does not match its length");
                c.transitions.resize(count);
                for (auto& t : c.transitions) {
                    int32_t a = 0;
                    uint32_t term = 0;
                    for (double& v : t.s) r.get(v);
                    r.get(a);
                    r.get(term);
                    for (double& v : t.s_next) r.get(v);
                    r.get(t.r);
                    if (term > 1) return bad("a terminal flag is neither 0 nor 1");
                    t.a = a;
                    t.terminal = term == 1;
                }
                break;
            }
            case kStarts: {
                uint64_t count;
                if (!r.get(count) || count > r.left() / kStateBytes || count * kStateBytes != r.left())
                    return bad("start-state count does not match its length");
                c.starts.resize(count);
                for (auto& st : c.starts)
                    for (double& v : st) r.get(v);
                break;
            }
            case kRngs: {
                uint64_t count;
                if (!r.get(count) || count > r.left() / 32 || count * 32 != r.left())
                    return bad("RNG count does not match its length");
                c.rngs.resize(count);
                for (auto& st : c.rngs)
                    for (uint64_t& v : st.s) r.get(v);
                break;
            }
            case kTargets: {
                if (version < 2) return bad("unknown section tag (TARGETS needs format version 2)");
                uint64_t count = 0;
                if (!r.get(count) || count > r.left() / sizeof(float) || count * sizeof(float) != r.left())
                    return fail(CheckpointError::TargetsMismatch, src,
                                "TARGETS count " + std::to_string(count) + " does not match its " +
                                    std::to_string(len) + " bytes");
                std::vector<float> v(count);
                for (float& x : v) {
                    r.get(x);
                    // A target is clamped to a finite range when computed: anything else is damage.
                    if (!std::isfinite(x)) return bad("a target is not finite");
                }
                c.targets = std::move(v);
                break;
            }
            default:
                return bad("unknown section tag");
        }
    }
    if (!have_meta) return fail(CheckpointError::Malformed, src, "no META section");
    if (!have_weights || c.weights.size() != c.meta.table_size)
        return fail(CheckpointError::Malformed, src,
                    "weights section holds " + std::to_string(c.weights.size()) + " floats, META says " +
                        std::to_string(c.meta.table_size));
    for (const auto& t : c.transitions)
        if (t.a < 0 || static_cast<uint32_t>(t.a) >= c.meta.action_count)
            return fail(CheckpointError::Malformed, src, "a transition has action " + std::to_string(t.a));
    if (c.targets && c.targets->size() != c.transitions.size())
        return fail(CheckpointError::TargetsMismatch, src,
                    "TARGETS holds " + std::to_string(c.targets->size()) + " targets for " +
                        std::to_string(c.transitions.size()) + " transitions");
    // Without its targets an LLFQI checkpoint would restart the value iteration from zero.
    if (c.meta.algo == "llfqi" && !c.targets)
        return fail(CheckpointError::TargetsMismatch, src, "an llfqi checkpoint without a TARGETS section");
    out = std::move(c);
    return {};
}

CheckpointResult write_checkpoint(const std::string& path, const Checkpoint& c) {
    for (const std::string* s : {&c.meta.board, &c.meta.task, &c.meta.algo})
        if (s->size() > kCheckpointNameMax)
            return fail(CheckpointError::NameTooLong, path, "'" + *s + "' is longer than 31 bytes");
    if (c.weights.size() != c.meta.table_size)
        return fail(CheckpointError::Malformed, path, "weights and META table_size differ");
    if (c.targets && c.targets->size() != c.transitions.size())
        return fail(CheckpointError::TargetsMismatch, path, "targets and transitions differ in count");
    const std::vector<uint8_t> bytes = encode_checkpoint(c);
    const std::string tmp = path + ".tmp";
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return fail(CheckpointError::Io, path, "cannot create " + tmp + ": " + errno_text());
    if (!write_all(fd, bytes.data(), bytes.size()) || ::fsync(fd) != 0) {
        const std::string e = errno_text();
        ::close(fd);
        ::unlink(tmp.c_str());
        return fail(CheckpointError::Io, path, "writing " + tmp + ": " + e);
    }
    if (::close(fd) != 0) {
        const std::string e = errno_text();
        ::unlink(tmp.c_str());
        return fail(CheckpointError::Io, path, "closing " + tmp + ": " + e);
    }
    if (::rename(tmp.c_str(), path.c_str()) != 0) {
        const std::string e = errno_text();
        ::unlink(tmp.c_str());
        return fail(CheckpointError::Io, path, "renaming " + tmp + ": " + e);
    }
    // The rename is durable only once the folder's entry is on disk.
    const std::size_t slash = path.rfind('/');
    const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
    const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd < 0) return fail(CheckpointError::Io, path, "cannot open folder " + dir + ": " + errno_text());
    const int rc = ::fsync(dfd);
    const std::string e = errno_text();
    ::close(dfd);
    if (rc != 0) return fail(CheckpointError::Io, path, "fsync of folder " + dir + ": " + e);
    return {};
}

CheckpointResult read_checkpoint(const std::string& path, Checkpoint& out) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        const CheckpointError e = errno == ENOENT ? CheckpointError::NotFound : CheckpointError::Io;
        return fail(e, path, "cannot open: " + errno_text());
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        ::close(fd);
        return fail(CheckpointError::Io, path, "not a regular file");
    }
    std::vector<uint8_t> bytes(static_cast<std::size_t>(st.st_size));
    std::size_t got = 0;
    while (got < bytes.size()) {
        const ssize_t r = ::read(fd, bytes.data() + got, bytes.size() - got);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) break;
        got += static_cast<std::size_t>(r);
    }
    ::close(fd);
    bytes.resize(got);
    return decode_checkpoint(bytes.data(), bytes.size(), out, path);
}

CheckpointResult check_compatible(const CheckpointMeta& got, const CheckpointMeta& want, const std::string& src) {
    if (got.board != want.board)
        return fail(CheckpointError::BoardMismatch, src, "written for board '" + got.board + "', this run is '" + want.board + "'");
    if (got.task != want.task)
        return fail(CheckpointError::TaskMismatch, src, "written for task '" + got.task + "', this run is '" + want.task + "'");
    // LLFQI's state (samples and targets) and a weight table cannot stand in for each other;
    // SARSA and DYNA share the weight table (a SARSA run ignores DYNA's transitions, a DYNA run
    // resumed from SARSA starts with an empty model), so they stay interchangeable.
    if ((got.algo == "llfqi") != (want.algo == "llfqi"))
        return fail(CheckpointError::AlgoMismatch, src,
                    "written by algo '" + got.algo + "', this run is '" + want.algo + "'");
    if (got.table_size != want.table_size)
        return fail(CheckpointError::TableSizeMismatch, src,
                    "weight table of " + std::to_string(got.table_size) + ", this run has " + std::to_string(want.table_size));
    if (got.state_dim != want.state_dim || got.action_count != want.action_count)
        return fail(CheckpointError::DimensionMismatch, src,
                    "state dim " + std::to_string(got.state_dim) + " / " + std::to_string(got.action_count) +
                        " actions, this run has " + std::to_string(want.state_dim) + " / " +
                        std::to_string(want.action_count));
    return {};
}

}  // namespace rtdyna::fw

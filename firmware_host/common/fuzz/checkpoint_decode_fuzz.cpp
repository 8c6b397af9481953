// libFuzzer harness: the checkpoint decoder (the file rtdyna and learn resume from) on arbitrary
// bytes. Each input is decoded twice: as it is (magic, version, size and CRC checks), and with its
// header's total size and its CRC-32 made to agree with it, so that mutations also reach the
// section parser behind the checksum. Whatever decodes must hold what check_compatible and the
// learners rely on, and must encode to a file that decodes to the same contents.
// fuzz-links: firmware_host/common/checkpoint.cpp
// fuzz-max-len: 4096
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "firmware_host/common/checkpoint.hpp"

using namespace rtdyna::fw;

namespace {

constexpr std::size_t kTotalAt = 16, kHeader = 24;

void check(const uint8_t* data, std::size_t size) {
    Checkpoint c;
    const CheckpointResult r = decode_checkpoint(data, size, c, "fuzz");
    if (!r.ok()) {
        if (r.message.find("fuzz") == std::string::npos) std::abort();  // every error names the file
        return;
    }
    if (c.weights.size() != c.meta.table_size) std::abort();
    for (const std::string* name : {&c.meta.board, &c.meta.task, &c.meta.algo})
        if (name->size() > kCheckpointNameMax) std::abort();  // write_checkpoint could not write it back
    if (c.meta.state_dim > rtdyna::learner::kMaxStateDim || c.meta.action_count > rtdyna::learner::kMaxActions)
        std::abort();
    for (const auto& t : c.transitions)
        if (t.a < 0 || static_cast<uint32_t>(t.a) >= c.meta.action_count) std::abort();
    if (c.targets && c.targets->size() != c.transitions.size()) std::abort();
    const std::vector<uint8_t> once = encode_checkpoint(c);
    Checkpoint back;
    if (!decode_checkpoint(once.data(), once.size(), back, "fuzz").ok()) std::abort();
    if (encode_checkpoint(back) != once) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    check(data, size);
    if (size < kHeader + 4) return 0;
    std::vector<uint8_t> fixed(data, data + size);
    const uint64_t total = size;
    std::memcpy(fixed.data() + kTotalAt, &total, 8);
    const uint32_t crc = crc32(fixed.data(), size - 4);
    std::memcpy(fixed.data() + size - 4, &crc, 4);
    check(fixed.data(), fixed.size());
    return 0;
}

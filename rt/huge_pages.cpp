#include "rt/huge_pages.hpp"

#include <sys/mman.h>

#include <cstdint>
#include <new>
#include <utility>

namespace rtdyna::rt {

namespace {
void* map_anonymous(std::size_t len) {
    void* p = ::mmap(nullptr, len, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    return p;
}
}  // namespace

HugePageBuffer::HugePageBuffer(std::size_t bytes) : bytes_(bytes) {
    if (bytes == 0) return;
    if (bytes < kHugePage) {  // less than one huge page: a huge page would only waste memory
        p_ = map_anonymous(bytes);
        mapped_ = bytes;
        return;
    }
    mapped_ = (bytes + kHugePage - 1) / kHugePage * kHugePage;
    // Over-map by one huge page and trim, so that the kept range starts on a 2 MiB boundary:
    // the kernel can only back aligned 2 MiB ranges with a huge page.
    const std::size_t span = mapped_ + kHugePage;
    void* raw = map_anonymous(span);
    const auto base = reinterpret_cast<std::uintptr_t>(raw);
    const std::uintptr_t start = (base + kHugePage - 1) & ~(std::uintptr_t{kHugePage} - 1);
    const std::size_t head = start - base;
    const std::size_t tail = span - head - mapped_;
    if (head) ::munmap(raw, head);
    if (tail) ::munmap(reinterpret_cast<void*>(start + mapped_), tail);
    p_ = reinterpret_cast<void*>(start);
    advised_ = ::madvise(p_, mapped_, MADV_HUGEPAGE) == 0;
}

HugePageBuffer::~HugePageBuffer() { release(); }

HugePageBuffer::HugePageBuffer(HugePageBuffer&& o) noexcept
    : p_(std::exchange(o.p_, nullptr)),
      bytes_(std::exchange(o.bytes_, 0)),
      mapped_(std::exchange(o.mapped_, 0)),
      advised_(std::exchange(o.advised_, false)) {}

HugePageBuffer& HugePageBuffer::operator=(HugePageBuffer&& o) noexcept {
    if (this != &o) {
        release();
        p_ = std::exchange(o.p_, nullptr);
        bytes_ = std::exchange(o.bytes_, 0);
        mapped_ = std::exchange(o.mapped_, 0);
        advised_ = std::exchange(o.advised_, false);
    }
    return *this;
}

void HugePageBuffer::release() noexcept {
    if (p_) ::munmap(p_, mapped_);
    p_ = nullptr;
}

}  // namespace rtdyna::rt

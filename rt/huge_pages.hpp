#pragma once
// Memory for large tables read at random places, backed by 2 MiB pages where the kernel allows.
//
// Why: the weight table (64 MiB by default) is read at about 160 unrelated places per planning
// update and per control step (16 tilings × every action). With 4 KiB pages each read is likely a
// TLB miss; the whole table is 32 pages of 2 MiB. Transparent huge pages are often in "madvise"
// mode (Debian 12's default here), so an ordinary new[] never gets them.
//
// HugePageBuffer maps anonymous memory aligned to 2 MiB and asks for huge pages with
// madvise(MADV_HUGEPAGE). That is a hint: where THP is off, or no huge page is free, the memory is
// ordinary 4 KiB pages and everything works the same, only slower. Less than 2 MiB is mapped as
// it is, without the hint. The memory starts zeroed and is not touched here (the owner's first
// write faults it in; mlockall locks it either way).
//
// Setup code: construct and destroy outside the real-time path (mmap/munmap are system calls).
#include <cstddef>

namespace rtdyna::rt {

class HugePageBuffer {
public:
    static constexpr std::size_t kHugePage = std::size_t{2} << 20;

    HugePageBuffer() noexcept = default;
    // Throws std::bad_alloc when the mapping fails (out of memory or address space).
    explicit HugePageBuffer(std::size_t bytes);
    ~HugePageBuffer();
    HugePageBuffer(HugePageBuffer&& o) noexcept;
    HugePageBuffer& operator=(HugePageBuffer&& o) noexcept;
    HugePageBuffer(const HugePageBuffer&) = delete;
    HugePageBuffer& operator=(const HugePageBuffer&) = delete;

    void* data() const noexcept { return p_; }
    std::size_t size() const noexcept { return bytes_; }
    // True when madvise(MADV_HUGEPAGE) was accepted (not a promise that every page is huge).
    bool huge_advised() const noexcept { return advised_; }

private:
    void release() noexcept;
    void* p_ = nullptr;
    std::size_t bytes_ = 0;   // requested size
    std::size_t mapped_ = 0;  // mapped length (a multiple of kHugePage when advised)
    bool advised_ = false;
};

}  // namespace rtdyna::rt

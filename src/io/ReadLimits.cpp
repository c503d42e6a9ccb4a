// ReadLimits.cpp — the memory a slice may take on this machine.
#include "voxwall/io/ReadLimits.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>

#include "voxwall/core/Error.h"

namespace voxwall::io {

namespace {

uint64_t usableMemory() {
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
    uint64_t m = pages > 0 && page > 0 ? uint64_t(pages) * uint64_t(page) : UINT64_MAX;
    for (const int res : {RLIMIT_AS, RLIMIT_DATA}) {
        struct rlimit rl {};
        if (::getrlimit(res, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY)
            m = std::min<uint64_t>(m, uint64_t(rl.rlim_cur));
    }
    return m;
}

}  // namespace

void checkSliceFits(const std::filesystem::path& file, uint64_t sliceBytes,
                    const std::string& what) {
    const uint64_t limit = usableMemory() / 4;
    if (sliceBytes > limit)
        fail<FormatError>(file,
                          "one slice of {} takes {:.1f} GB; slices of up to {:.1f} GB (a quarter "
                          "of the memory this process may use) can be converted",
                          what, double(sliceBytes) / 1e9, double(limit) / 1e9);
}

}  // namespace voxwall::io

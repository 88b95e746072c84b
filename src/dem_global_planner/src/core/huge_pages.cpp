#include "huge_pages.h"

#include <cstdint>

#include <sys/mman.h>

namespace dem_global_planner::detail
{
void adviseHugePages(void* data, std::size_t bytes)
{
#ifdef MADV_HUGEPAGE
  // Only whole 2 MiB pages inside the buffer can be advised.
  constexpr std::uintptr_t kHuge = std::uintptr_t(1) << 21;
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin)
    madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

}  // namespace dem_global_planner::detail

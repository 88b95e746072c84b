// Large search buffers backed by 2 MiB pages (fewer TLB misses on big grids; internal to the core).
#pragma once

#include <cstddef>
#include <vector>

namespace dem_global_planner::detail
{
/// Asks the kernel to back [data, data + bytes) with 2 MiB pages. Advice only: without transparent huge
/// pages (or MADV_HUGEPAGE) it does nothing, and it never fails.
void adviseHugePages(void* data, std::size_t bytes);

/// Grows `buffer` to at least `size` elements on fresh memory advised for huge pages (advice given before
/// the first write, while the pages are untouched). A buffer already large enough is left as it is, so a
/// buffer kept between calls allocates only when the grid grows. New elements are value-initialised.
template <class T>
void growOnHugePages(std::vector<T>& buffer, std::size_t size)
{
  if (buffer.size() >= size)
    return;
  buffer = std::vector<T>();
  buffer.reserve(size);
  adviseHugePages(buffer.data(), size * sizeof(T));
  buffer.resize(size);
}

}  // namespace dem_global_planner::detail

// The bucket queue's slow paths: reset, finding the next non-empty slice, loading a crowded slice.
#include "bucket_queue.h"

namespace dem_global_planner::detail
{
void BucketQueue::reset(double window_m, double first_f)
{
  for (std::int64_t w = 0; w < kWords; ++w)
  {
    for (std::uint64_t bits = used_[w]; bits != 0; bits &= bits - 1)
      head_[w * 64 + __builtin_ctzll(bits)] = kNil;
    used_[w] = 0;
  }
  pool_.clear();  // keeps capacity: no allocation next call
  free_ = kNil;
  current_.clear();
  inv_width_ = static_cast<double>(kBuckets - 4) / window_m;
  current_slice_ = static_cast<std::int64_t>(first_f * inv_width_);
  last_ = first_f;
  size_ = 0;
}

std::int64_t BucketQueue::nextUsedSlice() const
{
  // Queued slices lie in (current_slice_, current_slice_ + kBuckets): scan the ring once from there.
  const std::int64_t from = (current_slice_ + 1) & (kBuckets - 1);
  for (std::int64_t step = 0; step <= kWords; ++step)
  {
    const std::int64_t w = ((from / 64) + step) % kWords;
    std::uint64_t bits = used_[w];
    if (step == 0)
      bits &= ~std::uint64_t(0) << (from % 64);  // bits at or after `from`
    if (bits != 0)
    {
      const std::int64_t b = w * 64 + __builtin_ctzll(bits);
      return current_slice_ + 1 + ((b - from) & (kBuckets - 1));
    }
  }
  return current_slice_ + 1;  // unreachable while the queue is not empty
}

void BucketQueue::loadSlice(std::int32_t head)
{
  for (std::int32_t slot = head; slot != kNil;)
  {
    const Link& link = pool_[slot];
    current_.push_back(QueueEntry{ link.f, link.index });
    const std::int32_t next = link.next;
    release(slot);
    slot = next;
  }
  std::make_heap(current_.begin(), current_.end(), later);
}

}  // namespace dem_global_planner::detail

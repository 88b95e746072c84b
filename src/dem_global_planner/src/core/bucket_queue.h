// The open list of both A* searches: an exact monotone bucket queue over the keys f = g + h (internal).
//
// Why it is exact: with a consistent heuristic, a cell popped with key f_min pushes keys of at most
// f_min + window (window = sqrt(2) * resolution * (2 + k * max cost)), so all queued keys lie in
// [f_min, f_min + window]. The window is cut into kBuckets - 4 slices held in a ring of buckets; the slice
// being popped is kept as a binary min-heap on the exact key, so the pop order is that of a heap and each
// entry moves at most once (bucket -> heap). A ring bucket is a singly linked list through one shared pool
// of entries (recycled through a free list), so the ring itself is only kBuckets 32-bit heads and stays
// in cache, and the pool holds only the live entries. A bitmap of non-empty buckets skips empty slices.
// No allocation once the vectors have grown. Why these sizes: README_node.md ("The A* core").
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace dem_global_planner::detail
{
struct QueueEntry
{
  double f;            // key g + h, metres
  std::int32_t index;  // node index in the padded grid
};

class BucketQueue
{
public:
  /// Empties the queue; window_m > 0 bounds the spread of queued keys (metres), first_f is the first key.
  void reset(double window_m, double first_f);
  bool empty() const { return size_ == 0; }
  std::size_t size() const { return size_; }
  /// Queues `index` with key f; f must not exceed the last popped key by more than the window.
  void push(double f, std::int32_t index);
  /// An entry with the smallest f; requires !empty().
  QueueEntry pop();

private:
  static constexpr std::int64_t kBuckets = 1 << 16;  // ring size, a power of two (choice: README_node.md)
  static constexpr std::int64_t kWords = kBuckets / 64;
  static constexpr std::int32_t kNil = -1;  // end of a list
  struct Link                               // an entry of a ring bucket's list
  {
    double f;
    std::int32_t index;
    std::int32_t next;  // next pool slot of the same bucket (or of the free list), kNil at the end
  };
  std::int64_t nextUsedSlice() const;      // absolute slice of the next non-empty ring bucket
  void loadSlice(std::int32_t head);       // moves a bucket's list into current_ and frees its slots
  QueueEntry popSlice(std::int32_t head);  // smallest entry of a just-taken bucket, the rest to current_
  void release(std::int32_t slot)          // puts a pool slot on the free list
  {
    pool_[slot].next = free_;
    free_ = slot;
  }
  static bool later(const QueueEntry& a, const QueueEntry& b) { return a.f > b.f; }  // min-heap order

  std::vector<std::int32_t> head_ = std::vector<std::int32_t>(kBuckets, kNil);  // list head per bucket
  std::vector<Link> pool_;                                                      // storage of all ring entries
  std::int32_t free_ = kNil;                                                    // first free pool slot
  std::uint64_t used_[kWords] = {};                                             // bit set = ring bucket non-empty
  std::vector<QueueEntry> current_;                                             // min-heap of the slice being popped
  std::int64_t current_slice_ = 0;  // absolute slice number floor(f / slice width) of current_
  double inv_width_ = 1.0;          // 1 / slice width, 1/metres
  double last_ = 0.0;               // f of the last pop, metres
  std::size_t size_ = 0;
};

// push, pop and popSlice run once per queued cell: defined here so both searches inline them.

[[gnu::always_inline]] inline void BucketQueue::push(double f, std::int32_t index)
{
  // Rounding can put f one ulp below the last popped key although the heuristic is consistent.
  f = std::max(f, last_);
  const auto slice = static_cast<std::int64_t>(f * inv_width_);
  ++size_;
  if (slice <= current_slice_)
  {
    current_.push_back(QueueEntry{ f, index });
    std::push_heap(current_.begin(), current_.end(), later);
    return;
  }
  const std::int64_t b = slice & (kBuckets - 1);
  std::int32_t slot = free_;
  if (slot != kNil)
  {
    free_ = pool_[slot].next;
    pool_[slot] = Link{ f, index, head_[b] };
  }
  else
  {
    slot = static_cast<std::int32_t>(pool_.size());
    pool_.push_back(Link{ f, index, head_[b] });
  }
  head_[b] = slot;
  used_[b / 64] |= std::uint64_t(1) << (b % 64);
}

[[gnu::always_inline]] inline QueueEntry BucketQueue::pop()
{
  QueueEntry top;
  if (!current_.empty())
  {
    std::pop_heap(current_.begin(), current_.end(), later);
    top = current_.back();
    current_.pop_back();
  }
  else
  {
    current_slice_ = nextUsedSlice();
    const std::int64_t b = current_slice_ & (kBuckets - 1);
    used_[b / 64] &= ~(std::uint64_t(1) << (b % 64));
    const std::int32_t head = head_[b];
    head_[b] = kNil;
    top = popSlice(head);
  }
  last_ = top.f;
  --size_;
  return top;
}

[[gnu::always_inline]] inline QueueEntry BucketQueue::popSlice(std::int32_t head)
{
  // Fine slices mostly hold one or two entries: those need no heap.
  const Link first = pool_[head];
  release(head);
  if (first.next == kNil)
    return QueueEntry{ first.f, first.index };
  const Link second = pool_[first.next];
  if (second.next == kNil)
  {
    release(first.next);
    const bool first_smaller = first.f <= second.f;
    current_.push_back(first_smaller ? QueueEntry{ second.f, second.index } : QueueEntry{ first.f, first.index });
    return first_smaller ? QueueEntry{ first.f, first.index } : QueueEntry{ second.f, second.index };
  }
  current_.push_back(QueueEntry{ first.f, first.index });
  loadSlice(first.next);
  std::pop_heap(current_.begin(), current_.end(), later);
  const QueueEntry top = current_.back();
  current_.pop_back();
  return top;
}

}  // namespace dem_global_planner::detail

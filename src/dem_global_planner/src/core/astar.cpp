#include "dem_global_planner/astar.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <sys/mman.h>

namespace dem_global_planner
{
namespace
{
constexpr double kSqrt2 = 1.41421356237309504880;
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string describeCell(Cell c)
{
  std::ostringstream s;
  s << "(row " << c.row << ", col " << c.col << ")";
  return s.str();
}

std::string describeGrid(const CostGrid& g)
{
  std::ostringstream s;
  s << g.rows << " rows x " << g.cols << " cols";
  return s.str();
}

bool traversable(float c) { return std::isfinite(c); }


[[noreturn]] void throwNegativeCost(Cell c, float value)
{
  std::ostringstream s;
  s << "cost grid holds a negative cost " << value << " at " << describeCell(c)
    << "; costs must be >= 0 (non-finite = impassable) for the octile heuristic to stay admissible";
  throw std::invalid_argument(s.str());
}
// Checks the grid and returns its largest finite cost (0 when no cell is finite).
float validateGrid(const CostGrid& grid)
{
  if (grid.data == nullptr || grid.rows <= 0 || grid.cols <= 0)
    throw std::invalid_argument("cost grid is empty (" + describeGrid(grid) + "); give a rows x cols float32 grid");
  if (static_cast<long long>(grid.rows) * grid.cols >= std::numeric_limits<std::int32_t>::max())
    throw std::invalid_argument("cost grid of " + describeGrid(grid) + " is too large (at most 2^31-1 cells)");
  const std::size_t n = static_cast<std::size_t>(grid.rows) * grid.cols;
  float max_cost = 0.0f, min_cost = 0.0f;
  for (std::size_t i = 0; i < n; ++i)
  {
    const float c = grid.data[i];
    const bool finite = std::isfinite(c);
    max_cost = finite && c > max_cost ? c : max_cost;
    min_cost = finite && c < min_cost ? c : min_cost;
  }
  if (min_cost < 0.0f)
  {
    std::size_t i = 0;
    while (!(grid.data[i] < 0.0f && std::isfinite(grid.data[i])))
      ++i;
    throwNegativeCost(Cell{ static_cast<int>(i / grid.cols), static_cast<int>(i % grid.cols) }, grid.data[i]);
  }
  return max_cost;
}
}  // namespace

std::optional<Cell> nearestTraversable(const CostGrid& grid, Cell from, int radius_cells)
{
  if (grid.contains(from) && traversable(grid.at(from)))
    return from;
  std::optional<Cell> best;
  long long best_d2 = std::numeric_limits<long long>::max();
  auto consider = [&](int r, int c) {
    if (r < 0 || r >= grid.rows || c < 0 || c >= grid.cols)
      return;
    const Cell cell{ r, c };
    if (!traversable(grid.at(cell)))
      return;
    const long long dr = r - from.row, dc = c - from.col;
    const long long d2 = dr * dr + dc * dc;
    if (d2 < best_d2)
    {
      best_d2 = d2;
      best = cell;
    }
  };
  for (int ring = 1; ring <= radius_cells; ++ring)
  {
    for (int dc = -ring; dc <= ring; ++dc)
    {
      consider(from.row - ring, from.col + dc);
      consider(from.row + ring, from.col + dc);
    }
    for (int dr = -ring + 1; dr <= ring - 1; ++dr)
    {
      consider(from.row + dr, from.col - ring);
      consider(from.row + dr, from.col + ring);
    }
    // Every cell of the next ring is at least ring+1 cells away (Euclidean).
    if (best && best_d2 <= static_cast<long long>(ring + 1) * (ring + 1))
      break;
  }
  return best;
}

AStar::AStar(const AStarParams& params) { setParams(params); }

void AStar::setParams(const AStarParams& params)
{
  if (!(params.resolution_m > 0.0) || !std::isfinite(params.resolution_m))
    throw std::invalid_argument("resolution_m must be a finite number > 0 (metres per cell), got " +
                                std::to_string(params.resolution_m));
  if (!(params.cost_weight >= 0.0) || !std::isfinite(params.cost_weight))
    throw std::invalid_argument("cost_weight must be a finite number >= 0, got " + std::to_string(params.cost_weight));
  if (params.snap_radius_cells < 0)
    throw std::invalid_argument("snap_radius_cells must be >= 0, got " + std::to_string(params.snap_radius_cells));
  params_ = params;
}

Cell AStar::resolveEndpoint(const CostGrid& grid, Cell c, const char* name) const
{
  if (!grid.contains(c))
    throw std::invalid_argument(std::string(name) + " cell " + describeCell(c) + " is outside the grid of " +
                                describeGrid(grid));
  const float value = grid.at(c);
  if (traversable(value))
    return c;
  std::ostringstream s;
  s << name << " cell " << describeCell(c) << " is not traversable (cost = " << value << ")";
  if (!params_.snap_to_traversable)
  {
    s << "; choose a traversable cell or enable snapping to the nearest traversable cell";
    throw std::invalid_argument(s.str());
  }
  const std::optional<Cell> snapped = nearestTraversable(grid, c, params_.snap_radius_cells);
  if (!snapped)
  {
    s << " and no traversable cell lies within snap_radius_cells = " << params_.snap_radius_cells;
    throw std::invalid_argument(s.str());
  }
  return *snapped;
}

namespace
{
// Asks the kernel to back a large buffer with 2 MiB pages (fewer TLB misses on big grids). Advice only:
// without transparent huge pages it does nothing.
void adviseHugePages(void* data, std::size_t bytes)
{
#ifdef MADV_HUGEPAGE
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

// Neighbour directions: 4 straight then 4 diagonal.
constexpr int kDr[8] = { -1, 1, 0, 0, -1, -1, 1, 1 };
constexpr int kDc[8] = { 0, 0, -1, 1, -1, 1, -1, 1 };
constexpr std::uint8_t kNoParent = 255;
}  // namespace

void AStar::prepareBuffers(std::size_t cells)
{
  if (nodes_.size() < cells)
  {
    nodes_ = std::vector<Node>();
    nodes_.reserve(cells);  // untouched pages: advise before the first write
    adviseHugePages(nodes_.data(), cells * sizeof(Node));
    nodes_.resize(cells, Node{ 0.0, 0, kNoParent });  // stamp 0 is never live (generation >= 1)
  }
  // Stamps 2*generation and 2*generation+1 must not collide with stamps left by older calls.
  if (generation_ >= std::numeric_limits<std::uint32_t>::max() / 2 - 1)
  {
    for (Node& n : nodes_)
      n.stamp = 0;
    generation_ = 0;
  }
  ++generation_;
}

void AStar::BucketQueue::reset(double window_m, double first_f)
{
  for (std::int64_t w = 0; w < kWords; ++w)
  {
    for (std::uint64_t bits = used_[w]; bits != 0; bits &= bits - 1)
    {
      Bucket& b = ring_[w * 64 + __builtin_ctzll(bits)];
      b.size = 0;
      b.more.clear();  // keeps capacity: no allocation next call
    }
    used_[w] = 0;
  }
  current_.clear();
  inv_width_ = static_cast<double>(kBuckets - 4) / window_m;
  current_slice_ = static_cast<std::int64_t>(first_f * inv_width_);
  last_ = first_f;
  size_ = 0;
}

[[gnu::always_inline]] inline void AStar::BucketQueue::push(double f, std::int32_t index, std::int32_t row)
{
  // Rounding can put f one ulp below the last popped key although the heuristic is consistent.
  f = std::max(f, last_);
  const auto slice = static_cast<std::int64_t>(f * inv_width_);
  const QueueEntry e{ f, index, row };
  if (slice <= current_slice_)
  {
    current_.push_back(e);
    std::push_heap(current_.begin(), current_.end(), [](const QueueEntry& a, const QueueEntry& b) { return a.f > b.f; });
  }
  else
  {
    const std::int64_t b = slice & (kBuckets - 1);
    Bucket& bucket = ring_[b];
    if (bucket.size < Bucket::kInline)
      bucket.first[bucket.size] = e;
    else
      bucket.more.push_back(e);
    ++bucket.size;
    used_[b / 64] |= std::uint64_t(1) << (b % 64);
  }
  ++size_;
}

std::int64_t AStar::BucketQueue::nextUsedSlice() const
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

[[gnu::always_inline]] inline AStar::QueueEntry AStar::BucketQueue::pop()
{
  const auto later = [](const QueueEntry& a, const QueueEntry& b) { return a.f > b.f; };
  QueueEntry top;
  if (current_.empty())
  {
    current_slice_ = nextUsedSlice();
    const std::int64_t b = current_slice_ & (kBuckets - 1);
    Bucket& src = ring_[b];
    used_[b / 64] &= ~(std::uint64_t(1) << (b % 64));
    if (src.size == 1)  // the common case on fine slices: no heap needed
    {
      top = src.first[0];
    }
    else
    {
      current_.assign(src.first, src.first + std::min(src.size, Bucket::kInline));
      current_.insert(current_.end(), src.more.begin(), src.more.end());  // copies: capacities stay
      std::make_heap(current_.begin(), current_.end(), later);
      std::pop_heap(current_.begin(), current_.end(), later);
      top = current_.back();
      current_.pop_back();
    }
    src.size = 0;
    src.more.clear();
  }
  else
  {
    std::pop_heap(current_.begin(), current_.end(), later);
    top = current_.back();
    current_.pop_back();
  }
  last_ = top.f;
  --size_;
  return top;
}

std::vector<Cell> AStar::tracePath(std::int32_t goal_index, int cols) const
{
  std::vector<Cell> path;
  Cell c{ goal_index / cols, goal_index % cols };
  for (;;)
  {
    path.push_back(c);
    const std::uint8_t dir = nodes_[static_cast<std::size_t>(c.row) * cols + c.col].parent;
    if (dir == kNoParent)
      break;
    c = Cell{ c.row - kDr[dir], c.col - kDc[dir] };
  }
  std::reverse(path.begin(), path.end());
  return path;
}

AStarResult AStar::plan(const CostGrid& grid, Cell start, Cell goal)
{
  const float max_cost = validateGrid(grid);
  AStarResult result;
  result.start = resolveEndpoint(grid, start, "start");
  result.goal = resolveEndpoint(grid, goal, "goal");
  result.total_cost = kInf;

  const int rows = grid.rows, cols = grid.cols;
  const float* cost = grid.data;
  prepareBuffers(static_cast<std::size_t>(rows) * cols);
  const std::uint32_t seen = 2 * generation_, closed = seen + 1;
  Node* nodes = nodes_.data();

  const double res = params_.resolution_m;
  const double diag = res * kSqrt2;
  const double diag_minus_res = diag - res;
  const double half_k = 0.5 * params_.cost_weight;
  const int gr = result.goal.row, gc = result.goal.col;
  const std::int32_t goal_index = gr * cols + gc;
  auto heuristic = [&](int r, int c) {  // octile distance to the goal, metres
    const int dr = std::abs(r - gr), dc = std::abs(c - gc);
    return res * std::max(dr, dc) + diag_minus_res * std::min(dr, dc);
  };
  const double step_length[8] = { res, res, res, res, diag, diag, diag, diag };
  const std::int32_t offset[8] = { -cols, cols, -1, 1, -cols - 1, -cols + 1, cols - 1, cols + 1 };

  const std::int32_t start_index = result.start.row * cols + result.start.col;
  nodes[start_index] = Node{ 0.0, seen, kNoParent };
  const double h0 = heuristic(result.start.row, result.start.col);
  open_.reset(diag * (2.0 + params_.cost_weight * max_cost), h0);  // key window, see BucketQueue
  open_.push(h0, start_index, result.start.row);

  while (!open_.empty())
  {
    const QueueEntry top = open_.pop();
    const std::int32_t index = top.index;
    Node& here = nodes[index];
    if (here.stamp == closed)
      continue;  // stale entry (lazy deletion)
    here.stamp = closed;
    if (index == goal_index)
    {
      result.found = true;
      result.total_cost = here.g;
      result.path = tracePath(goal_index, cols);
      return result;
    }
    ++result.expansions;
    const int r = top.row, c = index - top.row * cols;
    const double g_here = here.g;
    const double ca = cost[index];
    auto relax = [&](int k) {
      const std::int32_t ni = index + offset[k];
      Node& next = nodes[ni];
      const std::uint32_t s = next.stamp;
      if (s == closed)
        return;
      const float cb = cost[ni];
      if (!std::isfinite(cb))
        return;  // impassable
      const double ng = g_here + step_length[k] * (1.0 + half_k * (ca + cb));  // DESIGN.md sec. 6 step cost
      if (s == seen && ng >= next.g)
        return;
      next = Node{ ng, seen, static_cast<std::uint8_t>(k) };
      const int nr = r + kDr[k];
      open_.push(ng + heuristic(nr, c + kDc[k]), ni, nr);
    };
    if (r > 0 && r < rows - 1 && c > 0 && c < cols - 1)
    {
#pragma GCC unroll 8
      for (int k = 0; k < 8; ++k)
        relax(k);
    }
    else
    {
      for (int k = 0; k < 8; ++k)
      {
        const int nr = r + kDr[k], nc = c + kDc[k];
        if (nr >= 0 && nr < rows && nc >= 0 && nc < cols)
          relax(k);
      }
    }
  }
  std::ostringstream s;
  s << "goal " << describeCell(result.goal) << " is unreachable from start " << describeCell(result.start)
    << ": the search exhausted all " << result.expansions << " traversable cells connected to the start";
  result.reason = s.str();
  return result;
}

}  // namespace dem_global_planner

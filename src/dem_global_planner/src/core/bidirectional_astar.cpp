// Parallel bidirectional A*: exactly optimal, one thread per direction (see bidirectional_astar.h).
#include "bidirectional_astar.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <sstream>
#include <thread>

namespace dem_global_planner::detail
{
// The algorithm. The step cost w(a, b) is symmetric, so the backward search from the goal runs on the same graph. With
// h_t(v) and h_s(v) the octile distances from v to the goal and to the start (both consistent), the
// balanced potentials are p_f(v) = (h_t(v) - h_s(v)) / 2 and p_b = -p_f. Reduced costs
// w_f(u, v) = w(u, v) - p_f(u) + p_f(v) = [w - h_t(u) + h_t(v)] / 2 + [w - h_s(v) + h_s(u)] / 2 >= 0 (each
// bracket >= 0 by consistency), likewise w_b, so each side is a Dijkstra on non-negative reduced costs:
// its pop keys k = g + p never decrease, and when it pops key k every cell whose reduced distance is
// below k has been popped and expanded with its exact g. Each side reads the other's g through atomics
// and keeps mu = the smallest g_f(v) + g_b(v) it has seen (every such sum is the cost of a real path).
//
// Stopping rule: stop when top_f + top_b >= mu, with top the keys g + p of the sides' last pops.
// Derivation of the constant: forward reduced distances are d'_f(v) = d(s, v) + p_f(v) - p_f(s) =
// key - p_f(s), backward d'_b(v) = d(v, t) + p_b(v) - p_b(t) = key + p_f(t); the classical rule of
// bidirectional Dijkstra on reduced costs, top'_f + top'_b >= mu' with mu' = mu + p_f(t) - p_f(s) (the
// reduced cost of any s-t path), becomes top_f - p_f(s) + top_b + p_f(t) >= mu + p_f(t) - p_f(s), i.e.
// top_f + top_b >= mu: in key terms the constant p_f(t) - p_f(s) = -octile(s, t) cancels exactly.
//
// Proof of exactness. Let P be an optimal path of cost L, and for v on P let a(v) be the reduced cost
// of P's prefix s..v, b(v) that of its suffix v..t; then a(v) + b(v) = L' = L + p_f(t) - p_f(s), a rises
// and b falls along P, and a(v) >= d'_f(v), b(v) >= d'_b(v). The rule fires with observed values T_f,
// T_b, M (T_f + T_b >= M). If L >= M then L = M (M is a real path cost), and the final scan, whose sums
// only fell since, returns L. Else L' < T'_f + T'_b. If no v on P has a(v) < T'_f, then b(s) = L' <
// T'_b, so s was expanded backward with g_b(s) = L and the scan sees g_f(s) + g_b(s) = L. Otherwise let
// u be the last such v: u was expanded forward with exact g_f(u) = d(s, u). If u = t the scan sees
// g_f(t) + 0 = L. Else its successor w on P has a(w) >= T'_f, so b(w) < T'_b: w was expanded backward
// with exact g_b(w) = d(w, t) and u's expansion set g_f(w) <= d(s, u) + w(u, w). Either way the final
// scan after both threads joined finds a cell with g_f + g_b <= L, and no sum is below L: it returns L.
//
// Concurrency. Stale reads can only delay the stop, never make it early: a side publishes its top key
// (release) every kSyncEvery pops, and keys only rise, so the other side sees a T_b at most the true
// one; mu only falls (atomic min), so a stale M is too large; both make T_f + T_b >= M harder to meet,
// and the proof above only needs T_b to be a key the other side really popped and M a real path cost.
// Store-load reordering (x86 does it) can hide a meeting: both sides write g at a cell and each reads
// the other's old +inf, so neither adds the sum to mu. That only leaves mu large (a later stop); the
// final scan over all cells after both threads joined (join = full synchronisation) takes the exact
// minimum of g_f + g_b and gives the meeting cell: forward parents lead to the start, backward parents
// to the goal. Expanded cells keep their exact g (a `closed` flag instead of g = -inf marks them).

namespace
{
constexpr int kSyncEvery = 64;  // pops between two exchanges of top keys, mu and the stop flag

// The g of a record that the other side reads concurrently (plain movs on x86).
double loadG(const double* g)
{
  double v;
  __atomic_load(g, &v, __ATOMIC_ACQUIRE);
  return v;
}
void storeG(double* g, double v)
{
  __atomic_store(g, &v, __ATOMIC_RELEASE);
}

void atomicMin(std::atomic<double>& target, double v)
{
  double current = target.load(std::memory_order_relaxed);
  while (v < current && !target.compare_exchange_weak(current, v, std::memory_order_release, std::memory_order_relaxed))
  {}
}

// Runs a function on a second thread; join() rethrows what it threw. Joins on destruction.
class Worker
{
public:
  explicit Worker(std::function<void()> body)
      : thread_([this, body = std::move(body)] {
        try
        {
          body();
        }
        catch (...)
        {
          error_ = std::current_exception();
        }
      })
  {}
  ~Worker()
  {
    if (thread_.joinable())
      thread_.join();
  }
  void join()
  {
    thread_.join();
    if (error_)
      std::rethrow_exception(error_);
  }

private:
  std::exception_ptr error_;  // declared before thread_: set up before the thread starts
  std::thread thread_;
};
}  // namespace

struct BidirectionalAStar::Meeting
{
  struct alignas(64) Shared  // one cache line each, so a write by one side does not evict the other's
  {
    std::atomic<double> value;
  };
  Shared mu{ kInf };                            // best g_f(v) + g_b(v) seen by either side, metres
  Shared top[2]{ { 0.0 }, { 0.0 } };            // last published pop key of side 0 (forward) and 1 (backward)
  alignas(64) std::atomic<bool> done{ false };  // a side met the stopping rule or exhausted its queue
};

struct BidirectionalAStar::Side
{
  Node* nodes;                             // this side's records (padded grid)
  const Node* other;                       // the other side's records (their g read atomically)
  BucketQueue* open;                       // this side's queue
  int direction;                           // 0 = forward from the start, 1 = backward from the goal
  std::int32_t source;                     // padded index of this side's source cell
  int src_row, src_col, dst_row, dst_col;  // padded source and target of this side
  SearchTerms terms;                       // geometry and step-cost terms (its goal fields unused)
  double window;                           // bucket queue key window, metres
  std::size_t expansions = 0;

  // Balanced potential of this side: (h_target - h_source) / 2, metres.
  double potential(int r, int c) const
  {
    return 0.5 * (terms.octile(r, c, dst_row, dst_col) - terms.octile(r, c, src_row, src_col));
  }
};

void BidirectionalAStar::searchSide(Side& me, Meeting& meeting)
{
  Node* const nodes = me.nodes;
  const Node* const other = me.other;
  BucketQueue& open = *me.open;
  const SearchTerms& terms = me.terms;
  storeG(&nodes[me.source].g, 0.0);
  const double p0 = me.potential(me.src_row, me.src_col);
  open.reset(me.window, p0);
  open.push(p0, me.source);
  double mu = meeting.mu.value.load(std::memory_order_acquire);
  double other_top = meeting.top[1 - me.direction].value.load(std::memory_order_acquire);
  int countdown = 0;
  while (!open.empty())
  {
    const QueueEntry top = open.pop();
    Node& here = nodes[top.index];
    if (here.closed)
      continue;  // stale entry (lazy deletion)
    if (--countdown < 0)
    {
      countdown = kSyncEvery;
      if (meeting.done.load(std::memory_order_acquire))
        return;
      meeting.top[me.direction].value.store(top.f, std::memory_order_release);
      other_top = meeting.top[1 - me.direction].value.load(std::memory_order_acquire);
      mu = std::min(mu, meeting.mu.value.load(std::memory_order_acquire));
    }
    if (top.f + other_top >= mu)
      break;  // stopping rule (see above)
    here.closed = 1;
    ++me.expansions;
    const double g_here = here.g;
    const int r = terms.rowOf(top.index), c = top.index - r * terms.width;
    relaxNeighbours(here, g_here, terms, [&](Node& next, int k, double ng) {
      storeG(&next.g, ng);
      next.parent = static_cast<std::uint8_t>(k);
      const auto index = static_cast<std::int32_t>(&next - nodes);
      open.push(ng + me.potential(r + kDr[k], c + kDc[k]), index);
      const double meet = ng + loadG(&other[index].g);  // +inf while the other side has not reached it
      if (meet < mu)
      {
        mu = meet;
        atomicMin(meeting.mu.value, meet);
      }
    });
  }
  meeting.done.store(true, std::memory_order_release);  // stopped, or this side's component is exhausted
}

void BidirectionalAStar::plan(const CostGrid& grid, double resolution_m, double cost_weight,
                              std::vector<Node>& forward_nodes, BucketQueue& forward_open,
                              const std::function<float()>& load_forward, AStarResult& result)
{
  // Both record arrays are filled at once, one per thread; the forward one is validated.
  float max_cost = 0.0f;
  {
    Worker loader([this, &grid] { copyGrid(grid, nodes_back_); });
    max_cost = load_forward();
    loader.join();
  }
  result.total_cost = kInf;
  const int width = grid.cols + 2;
  const double res = resolution_m;
  const SearchTerms terms{ width, 1.0 / width, res, res * kSqrt2, 0.5 * cost_weight, 0, 0 };
  const int sr = result.start.row + 1, sc = result.start.col + 1, gr = result.goal.row + 1, gc = result.goal.col + 1;
  const double window = terms.diag * (2.0 + cost_weight * max_cost);  // reduced step <= w + diag
  Side forward{
    forward_nodes.data(), nodes_back_.data(), &forward_open, 0, sr * width + sc, sr, sc, gr, gc, terms, window
  };
  Side backward{
    nodes_back_.data(), forward_nodes.data(), &open_back_, 1, gr * width + gc, gr, gc, sr, sc, terms, window
  };
  Meeting meeting;
  meeting.top[0].value.store(forward.potential(sr, sc));  // the first keys, lower bounds of all later ones
  meeting.top[1].value.store(backward.potential(gr, gc));
  {
    Worker back([&backward, &meeting] { searchSide(backward, meeting); });
    searchSide(forward, meeting);
    back.join();
  }
  result.expansions = forward.expansions + backward.expansions;

  // Final scan: the exact minimum of g_f + g_b over all cells (walls are -inf on both sides).
  const Node* const f = forward_nodes.data();
  const Node* const b = nodes_back_.data();
  const std::size_t cells = static_cast<std::size_t>(grid.rows + 2) * width;
  double best = kInf;
  std::size_t meet = 0;
  for (std::size_t i = 0; i < cells; ++i)
  {
    const double sum = f[i].g + b[i].g;
    if (sum < best && sum > -kInf)
    {
      best = sum;
      meet = i;
    }
  }
  if (best == kInf)
  {
    std::ostringstream s;
    s << "goal " << describeCell(result.goal) << " is unreachable from start " << describeCell(result.start)
      << ": the bidirectional search exhausted the " << result.expansions
      << " expanded traversable cells connected to the start or to the goal";
    result.reason = s.str();
    return;
  }
  result.found = true;
  result.total_cost = best;
  appendTrace(f, static_cast<std::int32_t>(meet), width, result.path);  // meeting cell .. start
  std::reverse(result.path.begin(), result.path.end());
  std::vector<Cell> rest;
  appendTrace(b, static_cast<std::int32_t>(meet), width, rest);  // meeting cell .. goal
  result.path.insert(result.path.end(), rest.begin() + 1, rest.end());
}

}  // namespace dem_global_planner::detail

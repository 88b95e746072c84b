// pybind11 module dem_global_planner.astar: the C++ A* core, called on numpy grids without copying them.
#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "dem_global_planner/astar.h"
#include "dem_global_planner/path_straightening.h"

namespace py = pybind11;
using dem_global_planner::AStar;
using dem_global_planner::AStarParams;
using dem_global_planner::AStarResult;
using dem_global_planner::Cell;
using dem_global_planner::CostGrid;
using dem_global_planner::PathStraighteningParams;
using dem_global_planner::StraightenedPath;

namespace
{
// The grid as a view on the numpy buffer: float32, 2-D, C-contiguous, else TypeError (no silent copy).
CostGrid viewGrid(const py::array& cost)
{
  if (!cost.dtype().is(py::dtype::of<float>()) || cost.ndim() != 2 || !(cost.flags() & py::array::c_style))
    throw py::type_error("cost must be a 2-D C-contiguous float32 array [rows, cols] (got dtype " +
                         std::string(py::str(cost.dtype())) + ", " + std::to_string(cost.ndim()) +
                         " dimensions); pass np.ascontiguousarray(cost, np.float32)");
  return CostGrid{ static_cast<const float*>(cost.data()), static_cast<int>(cost.shape(0)),
                   static_cast<int>(cost.shape(1)) };
}

// (row, col) -> Cell; values beyond int are clamped (they are out of bounds either way, and say so).
Cell toCell(const std::pair<long long, long long>& rc)
{
  const auto clampInt = [](long long v) {
    return static_cast<int>(std::clamp<long long>(v, std::numeric_limits<int>::min(), std::numeric_limits<int>::max()));
  };
  return Cell{ clampInt(rc.first), clampInt(rc.second) };
}

py::tuple cellTuple(Cell c)
{
  return py::make_tuple(c.row, c.col);
}

py::array_t<long long> pathArray(const AStarResult& r)
{
  py::array_t<long long> out({ static_cast<py::ssize_t>(r.path.size()), static_cast<py::ssize_t>(2) });
  auto m = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < r.path.size(); ++i)
  {
    m(i, 0) = r.path[i].row;
    m(i, 1) = r.path[i].col;
  }
  return out;
}

// Plans with one A* object per thread, so repeated calls reuse its buffers. The GIL is released while
// searching; `cost` stays referenced by the caller's frame meanwhile.
AStarResult runPlan(const py::array& cost, const std::pair<long long, long long>& start,
                    const std::pair<long long, long long>& goal, double resolution_m, double cost_weight, bool snap,
                    int snap_radius_cells, int threads)
{
  const CostGrid grid = viewGrid(cost);
  AStarParams params;
  params.resolution_m = resolution_m;
  params.cost_weight = cost_weight;
  params.snap_to_traversable = snap;
  params.snap_radius_cells = snap_radius_cells;
  params.threads = threads;
  thread_local AStar planner;
  try
  {
    planner.setParams(params);
    py::gil_scoped_release release;
    return planner.plan(grid, toCell(start), toCell(goal));
  }
  catch (const std::invalid_argument& e)
  {
    throw py::value_error(e.what());
  }
}

// The keyword defaults are AStarParams' (one definition; test/test_dem_parameters.py checks the docs).
const AStarParams kDefaults;
const PathStraighteningParams kStraightenDefaults;

// An int [n, 2] array of (row, col) -> cells (TypeError/ValueError naming the problem otherwise).
std::vector<Cell> toCells(const py::array& path)
{
  if (path.ndim() != 2 || path.shape(1) != 2 || !(path.dtype().kind() == 'i' || path.dtype().kind() == 'u'))
    throw py::type_error("path must be an integer array [n, 2] of (row, col) cells (got dtype " +
                         std::string(py::str(path.dtype())) + ", " + std::to_string(path.ndim()) +
                         " dimensions); pass the path plan() returned");
  const auto rc = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(path);
  const auto m = rc.unchecked<2>();
  std::vector<Cell> out(static_cast<std::size_t>(m.shape(0)));
  for (py::ssize_t i = 0; i < m.shape(0); ++i)
    out[static_cast<std::size_t>(i)] = toCell({ m(i, 0), m(i, 1) });
  return out;
}

py::array_t<long long> cellsArray(const std::vector<Cell>& cells)
{
  py::array_t<long long> out({ static_cast<py::ssize_t>(cells.size()), static_cast<py::ssize_t>(2) });
  auto m = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < cells.size(); ++i)
  {
    m(i, 0) = cells[i].row;
    m(i, 1) = cells[i].col;
  }
  return out;
}

struct StraightenResult  // what straighten returns
{
  py::array_t<long long> path;
  double total_cost, grid_cost, length_m, grid_length_m;
};

struct PlanResult  // what plan_detailed returns
{
  py::array_t<long long> path;
  double total_cost;
  std::size_t expansions;
  bool found;
  std::string reason;
  py::tuple start;
  py::tuple goal;
};
}  // namespace

PYBIND11_MODULE(astar, m)
{
  m.doc() =
      "8-connected grid A* (C++ core of dem_global_planner). Step cost from cell a to neighbour b: "
      "step_length_m * (1 + cost_weight * (C_a + C_b) / 2), step_length_m = resolution_m or "
      "resolution_m * sqrt(2); octile heuristic in metres; non-finite cells are impassable.";

  py::class_<PlanResult>(m, "PlanResult", "Result of plan_detailed.")
      .def_readonly("path", &PlanResult::path,
                    "int64 array [n, 2] of (row, col), start..goal inclusive; (0, 2) when not found")
      .def_readonly("total_cost", &PlanResult::total_cost, "sum of step costs, metres-equivalent; inf when not found")
      .def_readonly("expansions", &PlanResult::expansions, "number of cells expanded")
      .def_readonly("found", &PlanResult::found, "True when a path exists")
      .def_readonly("reason", &PlanResult::reason, "why no path was found ('' when found)")
      .def_readonly("start", &PlanResult::start, "(row, col) start actually used, after snapping")
      .def_readonly("goal", &PlanResult::goal, "(row, col) goal actually used, after snapping")
      .def("__repr__", [](const PlanResult& r) {
        return "<PlanResult found=" + std::string(r.found ? "True" : "False") +
               " cells=" + std::to_string(r.path.shape(0)) + " total_cost=" + std::to_string(r.total_cost) +
               " expansions=" + std::to_string(r.expansions) + ">";
      });

  py::class_<StraightenResult>(m, "StraightenResult", "Result of straighten.")
      .def_readonly("path", &StraightenResult::path,
                    "int64 array [m, 2] of (row, col): the kept cells of the input path, start..goal inclusive, "
                    "joined by straight segments")
      .def_readonly("total_cost", &StraightenResult::total_cost,
                    "sum of the segments' exact costs, metres-equivalent (<= grid_cost * (1 + 1e-12))")
      .def_readonly("grid_cost", &StraightenResult::grid_cost,
                    "cost of the input 8-connected path, metres-equivalent (plan()'s total_cost)")
      .def_readonly("length_m", &StraightenResult::length_m, "length of the straightened path, metres")
      .def_readonly("grid_length_m", &StraightenResult::grid_length_m, "length of the input path, metres")
      .def("__repr__", [](const StraightenResult& r) {
        return "<StraightenResult vertices=" + std::to_string(r.path.shape(0)) +
               " total_cost=" + std::to_string(r.total_cost) + " grid_cost=" + std::to_string(r.grid_cost) + ">";
      });

  m.def(
      "straighten",
      [](const py::array& cost, const py::array& path, double resolution_m, double cost_weight, int patience_cells,
         int max_segment_cells) {
        const CostGrid grid = viewGrid(cost);
        const std::vector<Cell> cells = toCells(path);
        PathStraighteningParams params;
        params.resolution_m = resolution_m;
        params.cost_weight = cost_weight;
        params.patience_cells = patience_cells;
        params.max_segment_cells = max_segment_cells;
        StraightenedPath r;
        try
        {
          py::gil_scoped_release release;
          r = dem_global_planner::straightenPath(grid, cells, params);
        }
        catch (const std::invalid_argument& e)
        {
          throw py::value_error(e.what());
        }
        return StraightenResult{ cellsArray(r.vertices), r.total_cost, r.grid_cost, r.length_m, r.grid_length_m };
      },
      py::arg("cost"), py::arg("path"), py::arg("resolution_m") = kStraightenDefaults.resolution_m,
      py::arg("cost_weight") = kStraightenDefaults.cost_weight,
      py::arg("patience_cells") = kStraightenDefaults.patience_cells,
      py::arg("max_segment_cells") = kStraightenDefaults.max_segment_cells,
      R"doc(Any-angle post-pass over an 8-connected path (path_straightening.h): greedily replace runs of it by
straight segments between its cells, each costed exactly over the cells it crosses,
sum(length_in_cell_m * (1 + cost_weight * C)), accepted only when it neither crosses nor touches (at a
corner) an untraversable cell and costs no more than the run it replaces.

cost: the grid plan() searched (C-contiguous float32 [rows, cols]); path: int [n, 2] (row, col), plan()'s.
resolution_m, cost_weight: plan()'s (metres per cell; dimensionless k).
patience_cells: costlier candidates in a row before the scan from a vertex stops, cells (>= 0).
max_segment_cells: most path cells one segment replaces, cells (0 = no limit).
Returns a StraightenResult (.path .total_cost .grid_cost .length_m .grid_length_m).
Raises ValueError for a path that is not 8-connected, leaves the grid or enters an untraversable cell.)doc");

  m.def(
      "segment_cells",
      [](std::pair<long long, long long> a, std::pair<long long, long long> b) {
        std::vector<Cell> crossed;
        for (const auto& c : dem_global_planner::traverseSegment(toCell(a), toCell(b), 1.0))
          if (c.length_m > 0.0)
            crossed.push_back(c.cell);
        return cellsArray(crossed);
      },
      py::arg("a"), py::arg("b"),
      "The cells (row, col) the straight segment between the centres of cells a and b crosses, in order from a "
      "to b (int64 [n, 2]; the cells it only touches at a grid corner are left out).");

  m.def(
      "segment_cost",
      [](const py::array& cost, std::pair<long long, long long> a, std::pair<long long, long long> b,
         double resolution_m, double cost_weight) {
        const CostGrid grid = viewGrid(cost);
        try
        {
          const auto s = dem_global_planner::segmentCost(grid, toCell(a), toCell(b), resolution_m, cost_weight);
          return py::make_tuple(s.passable, s.cost, s.length_m);
        }
        catch (const std::invalid_argument& e)
        {
          throw py::value_error(e.what());
        }
      },
      py::arg("cost"), py::arg("a"), py::arg("b"), py::arg("resolution_m") = kStraightenDefaults.resolution_m,
      py::arg("cost_weight") = kStraightenDefaults.cost_weight,
      "Exact cost of the straight segment between the centres of cells a and b (row, col): returns (passable, "
      "cost in metres-equivalent (inf when not passable), length in metres). Not passable: it crosses or "
      "touches a cell that is untraversable or outside the grid.");

  m.def(
      "plan",
      [](const py::array& cost, std::pair<long long, long long> start, std::pair<long long, long long> goal,
         double resolution_m, double cost_weight, bool snap, int snap_radius_cells, int threads) {
        const AStarResult r = runPlan(cost, start, goal, resolution_m, cost_weight, snap, snap_radius_cells, threads);
        return py::make_tuple(pathArray(r), r.found ? r.total_cost : std::numeric_limits<double>::infinity());
      },
      py::arg("cost"), py::arg("start"), py::arg("goal"), py::arg("resolution_m") = kDefaults.resolution_m,
      py::arg("cost_weight") = kDefaults.cost_weight, py::arg("snap") = kDefaults.snap_to_traversable,
      py::arg("snap_radius_cells") = kDefaults.snap_radius_cells, py::arg("threads") = kDefaults.threads,
      R"doc(Plan a least-cost 8-connected path on a cost grid.

cost: C-contiguous float32 array [rows, cols] in raster order (row 0 = north), used without copying;
      values >= 0 (dimensionless, the bundle's cost in [0, 1]); non-finite = impassable.
start, goal: (row, col) cells.
resolution_m: cell side, metres (> 0).
cost_weight: k in the step cost step_length_m * (1 + k * (C_a + C_b) / 2), dimensionless (>= 0).
snap: move an impassable start/goal to the nearest traversable cell within snap_radius_cells (cells).
threads: 1 = unidirectional A*, 2 = exactly optimal parallel bidirectional A* (two threads), 0 (default)
         = 2 on grids of at least AStarParams::bidirectional_min_cells cells, else 1.
Returns (path, total_cost): path int64 [n, 2] of (row, col) from start to goal inclusive and the total
cost in metres-equivalent; no path gives shape (0, 2) and inf.
Raises TypeError for a grid that is not C-contiguous float32, ValueError for start/goal out of bounds or
impassable (when snap is False), negative costs or bad parameters.)doc");

  m.def(
      "plan_detailed",
      [](const py::array& cost, std::pair<long long, long long> start, std::pair<long long, long long> goal,
         double resolution_m, double cost_weight, bool snap, int snap_radius_cells, int threads) {
        const AStarResult r = runPlan(cost, start, goal, resolution_m, cost_weight, snap, snap_radius_cells, threads);
        return PlanResult{ pathArray(r), r.total_cost,       r.expansions,     r.found,
                           r.reason,     cellTuple(r.start), cellTuple(r.goal) };
      },
      py::arg("cost"), py::arg("start"), py::arg("goal"), py::arg("resolution_m") = kDefaults.resolution_m,
      py::arg("cost_weight") = kDefaults.cost_weight, py::arg("snap") = kDefaults.snap_to_traversable,
      py::arg("snap_radius_cells") = kDefaults.snap_radius_cells, py::arg("threads") = kDefaults.threads,
      "Same arguments as plan(); returns a PlanResult with .path .total_cost .expansions .found .reason "
      ".start .goal (start/goal after snapping, (row, col)).");
}

"""Terrain families of issue 19 (side_slope, trench, holes, steps, narrow, dead_end): each family's shape
measured from the heights and the mask alone (not from the generator's own numbers where a measurement
is possible), the invariants every terrain keeps, and clear errors for bad parameters."""
import math

import numpy as np
import pytest
from scipy import ndimage
from skimage.graph import MCP_Geometric

from nanuk_sim import procedural as P
from nanuk_sim.procedural import CourseParams
from nanuk_sim.terrain import HazardThresholds

THR = HazardThresholds()
VW = P.VEHICLE_WIDTH_M
RES = 0.1
SEEDS = range(5)


def cell_of(t, x, y):
    r, c, inside = t.to_cell(np.asarray(x, float), np.asarray(y, float))
    assert np.all(inside)
    return r, c


def grown_free(t, half_m=VW / 2 + 0.15, from_edges=False):
    """Free cells for the vehicle's centre: hazards grown by a disk of half_m rounded up to whole cells (as
    way_around_exists), or (from_edges) by half_m from the hazard cells' edges: a cell centre is free when
    it lies more than half_m + half a cell from every hazard cell's centre."""
    if from_edges:
        lim = half_m / t.resolution + 0.5
        rad = int(np.ceil(lim))
        yy, xx = np.mgrid[-rad:rad + 1, -rad:rad + 1]
        return ~ndimage.binary_dilation(t.hazard, structure=xx ** 2 + yy ** 2 < lim * lim)
    rad = int(np.ceil(half_m / t.resolution))
    yy, xx = np.mgrid[-rad:rad + 1, -rad:rad + 1]
    return ~ndimage.binary_dilation(t.hazard, structure=xx ** 2 + yy ** 2 <= rad * rad)


def start_component(t, free):
    labels, _ = ndimage.label(free)
    r, c = cell_of(t, t.start[0], t.start[1])
    assert labels[r, c] != 0
    return labels == labels[r, c]


def on_line_specs(t, type_=None):
    return [s for s in t.info["hazards"] if s.get("on_line") and (type_ is None or s["type"] == type_)]


def local_uv(t, spec):
    xs, ys = t.cell_centres()
    gx, gy = np.meshgrid(xs, ys)
    dx, dy = gx - spec["x"], gy - spec["y"]
    th = spec["theta"]
    return dx * np.cos(th) + dy * np.sin(th), -dx * np.sin(th) + dy * np.cos(th)


# ---- every family --------------------------------------------------------------------------------
def test_families_are_appended_kinds():
    assert P.KINDS[:5] == ("flat", "pits", "slopes", "rugged", "mixed")
    assert P.FAMILIES == ("side_slope", "trench", "holes", "steps", "narrow", "dead_end")
    assert set(P.FAMILIES) <= set(P.KINDS)


@pytest.mark.parametrize("kind", P.FAMILIES)
@pytest.mark.parametrize("seed", SEEDS)
def test_family_invariants(kind, seed):
    """Start and goal clear, a vehicle-wide way (independent flood fill; narrow: bare half width, its
    passages are narrower than the clearance), hazards on or across the line, heights finite."""
    t = P.generate(kind, seed)
    assert t.info["kind"] == kind and np.all(np.isfinite(t.height))
    assert not t.hazard_at(np.array([0.0, 40.0]), np.zeros(2)).any()
    for cx in (0.0, 40.0):
        xs, ys = t.cell_centres()
        gx, gy = np.meshgrid(xs, ys)
        assert not t.hazard[np.hypot(gx - cx, gy) <= 3.5].any()
    free = grown_free(t, VW / 2, from_edges=True) if kind == "narrow" else grown_free(t)
    comp = start_component(t, free)
    assert comp[cell_of(t, 40.0, 0.0)]
    assert on_line_specs(t), "no feature on the start-goal line"
    if kind not in ("narrow", "steps"):   # narrow: the line may pass a passage; steps: climbable ones are free
        xs = np.arange(0.0, 40.0, t.resolution / 2)
        assert t.hazard_at(xs, np.zeros_like(xs)).any(), "the straight line meets no hazard"


@pytest.mark.parametrize("kind", P.FAMILIES)
def test_family_80m_course_is_consistent(kind):
    t = P.generate(kind, 3, CourseParams(course_length_m=80.0))
    assert t.goal == (80.0, 0.0) and t.x_east >= 80.0 + 5.0
    comp = start_component(t, grown_free(t, VW / 2, from_edges=True) if kind == "narrow" else grown_free(t))
    assert comp[cell_of(t, 80.0, 0.0)]


# ---- side_slope ----------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", SEEDS)
def test_side_slope_tilts_across_the_route(seed):
    """A plane fitted to the ground within 3 m of the line (hazards and 1.5 m round them left out):
    cross tilt 8-20 deg, along grade <= 3 deg; the hillside itself is nowhere a hazard (no slope term);
    pits below and bumps above it on the line."""
    t = P.generate("side_slope", seed)
    xs, ys = t.cell_centres()
    gx, gy = np.meshgrid(xs, ys)
    near_haz = ndimage.binary_dilation(t.hazard, iterations=15)
    sel = (np.abs(gy) <= 3.0) & (gx >= 0) & (gx <= 40) & ~near_haz
    A = np.column_stack([gx[sel], gy[sel], np.ones(sel.sum())])
    (ax, ay, _), *_ = np.linalg.lstsq(A, t.height[sel].astype(float), rcond=None)
    cross = math.degrees(math.atan(abs(ay)))
    assert 8.0 - 0.5 <= cross <= 20.0 + 0.5, cross
    assert math.degrees(math.atan(abs(ax))) <= 3.0 + 0.5
    assert cross == pytest.approx(abs(t.info["cross_slope_deg"]), abs=0.6)
    # the hillside is drivable: away from the hazards, nothing is as steep as slope_deg
    s = t.slope_deg(THR.slope_smooth_m)
    assert s[~near_haz].max() < THR.slope_deg
    kinds = {h["type"] for h in t.info["hazards"]}
    assert "pit" in kinds or "bump" in kinds


def test_side_slope_has_pits_and_bumps_over_seeds():
    types = [h["type"] for s in SEEDS for h in P.generate("side_slope", s).info["hazards"]]
    assert types.count("pit") >= 5 and types.count("bump") >= 3


# ---- trench --------------------------------------------------------------------------------------
def ditch_of(spec):
    return spec["parts"][0] if "parts" in spec else spec


@pytest.mark.parametrize("seed", SEEDS)
def test_trench_dimensions_and_open_ends(seed):
    """Measured in each ditch's own frame: masked length 5-15 m, width 0.8-2 m, depth 0.4-1 m below the
    ground round it; at least one end has free space (for the vehicle) beyond it, joined to the start."""
    t = P.generate("trench", seed)
    comp = start_component(t, grown_free(t))
    trenches = [s for s in t.info["hazards"] if s["type"] == "trench"]
    assert len(on_line_specs(t, "trench")) >= 2
    for spec in trenches:
        d = ditch_of(spec)
        u, v = local_uv(t, d)
        inside = (np.abs(u) <= d["half_length"] + 0.3) & (np.abs(v) <= d["half_width"] + 0.3)
        ring = ((np.abs(u) <= d["half_length"] + 2.0) & (np.abs(v) <= d["half_width"] + 2.0) & ~inside
                & ~t.hazard)
        ground = np.median(t.height[ring])
        deep = (t.height <= ground - THR.depth_m) & inside
        length = np.ptp(u[deep]) + RES
        width = np.ptp(v[deep & (np.abs(u) < 1.0)]) + RES
        assert 5.0 - 2 * RES <= length <= 15.0 + RES, length
        assert 0.8 - 2 * RES <= width <= 2.0 + RES, width
        assert 0.4 - 0.08 <= ground - t.height[inside].min() <= 1.0 + 0.08
        # ends: a probe 0.7-2.0 m beyond the end along the axis, in the start's free component
        open_found = []
        for sgn in (-1.0, 1.0):
            ok = False
            for k in np.arange(0.7, 2.01, 0.1):
                px = d["x"] + sgn * (d["half_length"] + k) * np.cos(d["theta"])
                py = d["y"] + sgn * (d["half_length"] + k) * np.sin(d["theta"])
                r, c, inside_grid = t.to_cell(px, py)
                ok |= bool(inside_grid and comp[r, c])
            open_found.append(ok)
        assert any(open_found), f"ditch at ({d['x']:.1f}, {d['y']:.1f}) has no open end"
        if not all(spec["open_ends"]):   # closed at one end by a wall: the other end is the way round
            assert open_found[spec["open_ends"].index(True)]
            # from the closed end straight to the terrain's edge, unbroken
            ex, ey = spec["closed_end"]
            edge = t.y_north if ey > spec["y"] else t.y_south
            ys = np.linspace(ey, edge, 2000)[:-1]
            assert t.hazard_at(np.full_like(ys, ex), ys).all()


def test_trench_some_closed_at_one_end_and_all_angles():
    closed, angles = 0, []
    for s in range(8):
        for spec in on_line_specs(P.generate("trench", s), "trench"):
            closed += not all(spec["open_ends"])
            a = math.degrees(ditch_of(spec)["theta"]) % 180
            angles.append(a)
    assert closed >= 3
    assert min(angles) < 50 and max(angles) > 130   # oblique both ways, not only square to the route


# ---- holes ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", SEEDS)
def test_holes_smaller_than_the_vehicle(seed):
    """Every masked hole spans less than the vehicle's length (0.98 m); the rim diameters are 0.4-1.0 m;
    on the line one hole alone and one group of 2-5."""
    t = P.generate("holes", seed)
    labels, n = t.hazard_labels()
    xs, ys = t.cell_centres()
    gx, gy = np.meshgrid(xs, ys)
    for i in range(1, n + 1):
        comp = labels == i
        px, py = gx[comp], gy[comp]
        # extent between the outermost cell centres (the masked disk is at most ~0.97 of the rim diameter)
        span = max(np.ptp(px), np.ptp(py), np.hypot(np.ptp(px), np.ptp(py)) / math.sqrt(2))
        assert span < 0.98, span
    holes = [h for s in t.info["hazards"] for h in (s["parts"] if "parts" in s else [s])]
    assert all(0.4 <= h["diameter"] <= 1.0 for h in holes)
    types = [s["type"] for s in on_line_specs(t)]
    assert "hole" in types and "hole_group" in types
    assert all(2 <= s["count"] <= 5 for s in t.info["hazards"] if s["type"] == "hole_group")
    assert n >= len(holes) - 1   # holes of a group stay apart (rim to rim >= 0.3 m)


def test_holes_include_some_narrower_than_the_vehicle_width_and_tight_groups():
    diam, gaps = [], []
    for s in SEEDS:
        for spec in P.generate("holes", s).info["hazards"]:
            parts = spec.get("parts", [spec])
            diam += [h["diameter"] for h in parts]
            for a in range(len(parts)):
                for b in range(a + 1, len(parts)):
                    ha, hb = parts[a], parts[b]
                    gaps.append(np.hypot(ha["x"] - hb["x"], ha["y"] - hb["y"]) - (ha["diameter"] + hb["diameter"]) / 2)
    assert sum(d < VW for d in diam) >= 5
    assert min(gaps) < VW   # a gap in a group the vehicle cannot drive through


# ---- steps ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", SEEDS)
def test_steps_mask_is_the_ledge_rule(seed):
    """The mask is exactly the cells where the heights change by >= climb_limit_m within one cell (the
    ground's own incline adds < 1 cm over two cells); climbable and unclimbable steps on the line."""
    t = P.generate("steps", seed)
    limit = P.StepsParams().climb_limit_m
    rise = P.ledge_rise(t.height.astype(float))
    assert np.array_equal(t.hazard, rise >= limit)
    kinds = [s["climbable"] for s in on_line_specs(t, "step")]
    assert True in kinds and False in kinds


@pytest.mark.parametrize("seed", SEEDS)
def test_steps_climbable_are_free_and_unclimbable_are_marked(seed):
    t = P.generate("steps", seed)
    f = P.StepsParams()
    for spec in t.info["hazards"]:
        u, v = local_uv(t, spec)
        inside = (np.abs(u) <= spec["half_length"]) & (np.abs(v) <= spec["half_width"])
        edge = inside & ~ndimage.binary_erosion(inside)
        edge[[0, -1], :] = False   # a step running off the terrain has no edge at the terrain's edge
        edge[:, [0, -1]] = False
        near = ndimage.binary_dilation(inside, iterations=2)
        ring = ndimage.binary_dilation(inside, iterations=6) & ~ndimage.binary_dilation(inside, iterations=3)
        measured = abs(np.median(t.height[inside & ~edge] if (inside & ~edge).any() else t.height[inside])
                       - np.median(t.height[ring]))
        if spec["climbable"]:
            assert f.climbable_m[0] - 0.02 <= measured <= f.climbable_m[1] + 0.02
            assert not t.hazard[near].any(), "a climbable step is marked"
        else:
            assert f.unclimbable_m[0] - 0.02 <= measured <= f.unclimbable_m[1] + 0.02
            assert t.hazard[edge].all(), "an unclimbable step's edge is not marked"
            # both sides of the edge: the cells just outside are marked too (up and down are the same ledge)
            outside = ndimage.binary_dilation(inside) & ~inside
            assert t.hazard[outside].mean() > 0.95


def test_steps_have_every_shape_over_seeds():
    shapes = {s["shape"] for k in range(6) for s in P.generate("steps", k).info["hazards"]}
    assert shapes == {"curb", "platform", "basin"}


# ---- narrow --------------------------------------------------------------------------------------
def free_run_along(t, x0, y0, th, half=1.5):
    """Length of the free stretch through (x0, y0) along direction th (edge to edge of hazard cells)."""
    s = np.arange(-half, half, 0.002)
    haz = t.hazard_at(x0 + s * np.cos(th), y0 + s * np.sin(th))
    mid = len(s) // 2
    if haz[mid]:
        return 0.0
    lo = mid - np.argmax(haz[:mid][::-1])
    hi = mid + np.argmax(haz[mid:])
    return float(s[hi] - s[lo])


def bottleneck_width(t):
    """Twice the largest clearance (m, centre to a hazard cell's edge) the vehicle's centre can keep
    from start to goal: the width of the narrowest place the best way passes."""
    clear = ndimage.distance_transform_edt(~t.hazard) * t.resolution - t.resolution / 2
    (rs, cs), (rg, cg) = cell_of(t, 0.0, 0.0), cell_of(t, 40.0, 0.0)
    lo, hi = 0.0, 3.0
    for _ in range(30):
        mid = (lo + hi) / 2
        labels, _ = ndimage.label(clear >= mid, structure=np.ones((3, 3), bool))
        ok = labels[rs, cs] != 0 and labels[rs, cs] == labels[rg, cg]
        lo, hi = (mid, hi) if ok else (lo, mid)
    return 2 * lo


@pytest.mark.parametrize("seed", SEEDS)
def test_narrow_passages_are_1_1_to_1_6_vehicle_widths(seed):
    t = P.generate("narrow", seed)
    walls = [s for s in t.info["hazards"] if s["type"] == "wall"]
    assert walls and walls[0]["full_span"]
    for w in walls:
        for ps in w["passages"]:
            # between the faces' feet: the surface slopes from the last wall cell's centre to the first free
            # cell's, so the way is a cell narrower than the free cells (a vehicle passing the free cells
            # edge to edge would ride up the faces)
            width = free_run_along(t, ps["x"], ps["y"], w["theta"]) - RES
            assert 1.1 * VW - 1e-6 <= width <= 1.6 * VW + 1e-6, (width / VW, ps)
    # a full-span wall: its passages are the only way, so the best way is no wider than 1.6 vehicle widths
    assert 1.1 * VW - RES <= bottleneck_width(t) - RES <= 1.6 * VW + RES / 2


def test_narrow_some_walls_leave_a_way_round():
    spans = [w["full_span"] for s in range(6) for w in P.generate("narrow", s, CourseParams(course_length_m=80.0))
             .info["hazards"]]
    assert True in spans and False in spans


# ---- dead_end ------------------------------------------------------------------------------------
def shortest_way_m(t, free):
    """Shortest way (m) for the vehicle's centre from start to goal over free cells: the 8-connected
    shortest path (MCP), pulled taut (each point joined to the farthest later one in line of sight over
    free cells), so its length is close to the Euclidean shortest way's."""
    cost = np.where(free, 1.0, np.inf)
    mcp = MCP_Geometric(cost, fully_connected=True)
    s, g = cell_of(t, *t.start[:2]), cell_of(t, *t.goal)
    s, g = tuple(int(v) for v in s), tuple(int(v) for v in g)
    mcp.find_costs([s], [g])
    path = np.array(mcp.traceback(g), dtype=float)

    def visible(a, b):
        n = int(np.ceil(np.hypot(*(b - a)) * 2)) + 1
        rc = np.rint(a[None, :] + (b - a)[None, :] * np.linspace(0, 1, n)[:, None]).astype(int)
        return bool(free[rc[:, 0], rc[:, 1]].all())
    i, length = 0, 0.0
    while i < len(path) - 1:
        j = i + 1
        while j + 1 < len(path) and visible(path[i], path[j + 1]):
            j += 1
        length += float(np.hypot(*(path[j] - path[i])))
        i = j
    return length * t.resolution


@pytest.mark.parametrize("seed", SEEDS)
def test_dead_end_blocks_the_line_and_forces_a_10_to_40_m_detour(seed):
    t = P.generate("dead_end", seed)
    free = grown_free(t)
    # the straight line meets the barrier, and so does the local planner's whole search corridor
    xs = np.arange(0.0, 40.0, 0.05)
    assert t.hazard_at(xs, np.zeros_like(xs)).any()
    xs_, ys_ = t.cell_centres()
    corridor = np.abs(ys_)[:, None] <= P.DeadEndParams().corridor_half_width_m
    labels, _ = ndimage.label(free & corridor)
    (rs, cs), (rg, cg) = cell_of(t, 0.0, 0.0), cell_of(t, 40.0, 0.0)
    assert labels[rs, cs] != labels[rg, cg], "a way round inside the 10 m corridor"
    extra = shortest_way_m(t, free) - 40.0
    assert 10.0 <= extra <= 40.0, extra
    barrier = [s for s in t.info["hazards"] if s.get("barrier")]
    assert len(barrier) == 1 and barrier[0]["type"] in ("wall", "ditch", "bank")
    assert t.rows * t.resolution >= 2 * abs(barrier[0]["open_end"][1])   # the terrain holds the detour


def test_dead_end_barrier_kinds_and_80m():
    kinds = {P.generate("dead_end", s).info["barrier"] for s in range(8)}
    assert kinds == {"wall", "ditch", "bank"}
    t = P.generate("dead_end", 1, CourseParams(course_length_m=80.0))
    free = grown_free(t)
    extra = shortest_way_m(t, free) - 80.0
    assert 10.0 <= extra <= 40.0, extra


@pytest.mark.parametrize("seed", SEEDS)
def test_cul_de_sac_opens_towards_the_start(seed):
    """From inside a U: free towards the start out of its mouth, walled towards the back and both sides;
    its pocket is reachable from the start (so it can be entered, and left only through its mouth)."""
    t = P.generate("dead_end", seed)
    comp = start_component(t, grown_free(t))
    us = [s for s in t.info["hazards"] if s["type"] == "cul_de_sac"]
    assert us, "no cul-de-sac"
    for u in us:
        c = np.array([u["x"], u["y"]])
        to_start = math.atan2(-c[1], -c[0])
        assert abs((u["opening_rad"] - to_start + math.pi) % (2 * math.pi) - math.pi) <= math.radians(15.0) + 1e-9

        def hits(angle, dist):
            s = np.arange(0.0, dist, 0.02)
            return t.hazard_at(c[0] + s * math.cos(angle), c[1] + s * math.sin(angle)).any()
        a = u["opening_rad"]
        assert not hits(a, u["inner_depth"] / 2 + u["wall"] + 1.0)                        # the mouth
        assert hits(a + math.pi, u["inner_depth"] / 2 + u["wall"] + 0.1)                  # the back wall
        assert hits(a + math.pi / 2, u["inner_width"] / 2 + u["wall"] + 0.1)              # the arms
        assert hits(a - math.pi / 2, u["inner_width"] / 2 + u["wall"] + 0.1)
        assert comp[cell_of(t, *c)], "the pocket cannot be entered"


# ---- bad parameters ------------------------------------------------------------------------------
@pytest.mark.parametrize("kind, field, sub, value, match", [
    ("steps", "steps", "climbable_m", (0.05, 0.13), "climb_limit_m"),
    ("steps", "steps", "unclimbable_m", (0.10, 0.3), "climb_limit_m"),
    ("narrow", "narrow", "gap_vehicle_widths", (0.9, 1.6), "wider than the vehicle"),
    ("side_slope", "side_slope", "cross_slope_deg", (8.0, 30.0), "hazard slope"),
    ("trench", "trench", "depth_m", (0.05, 1.0), "pit threshold"),
    ("dead_end", "dead_end", "barrier_kinds", ("moat",), "barrier_kinds"),
    ("dead_end", "dead_end", "detour_m", (30.0, 10.0), "detour_m"),
    ("holes", "holes", "group_size", (1, 3), "group_size"),
])
def test_bad_family_parameters_are_clear_errors(kind, field, sub, value, match):
    p = CourseParams()
    setattr(getattr(p, field), sub, value)
    with pytest.raises(ValueError, match=match):
        P.generate(kind, 0, p)

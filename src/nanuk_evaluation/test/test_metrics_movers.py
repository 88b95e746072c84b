"""Issue 22 metrics against hand-made trials: a COLLISION event fails the trial; ghost cells are the lethal
cells a moving body left more than ghost_grace_s before (not where it is, not beside a static hazard) and
that the LiDAR has seen free since (not out of view: behind a wall, too far, behind a body);
time lost counts standing near a body after the first motion only."""
from __future__ import annotations

import numpy as np

from nanuk_evaluation.metrics import (MetricParams, Trajectory, cells_in_view, evaluate_trial, ghost_cells, mover_inputs,
                                     worst_ghosts)
from nanuk_sim.terrain import Terrain


def field() -> Terrain:
    return Terrain(np.zeros((100, 300), np.float32), np.zeros((100, 300), bool), 0.1, x_west=-5.0, y_north=5.0)


def drive(stand_from: float, stand_to: float) -> Trajectory:
    """0.5 m/s along y = 0 for 40 s, standing still between stand_from and stand_to (s)."""
    t = np.arange(0.0, 40.0, 0.1)
    moving = (t < stand_from) | (t > stand_to)
    x = np.concatenate([[0.0], np.cumsum(np.where(moving[1:], 0.05, 0.0))])
    return Trajectory(t=t, x=x, y=np.zeros_like(t), yaw=np.zeros_like(t))


def walker_track(x: float = 9.0) -> np.ndarray:
    """A walker crossing y from -3 to 3 at x between t 8 and 14 s (rows t, id, x, y, yaw, sx, sy)."""
    t = np.arange(0.0, 40.0, 0.1)
    y = np.clip(-3.0 + (t - 8.0), -3.0, 3.0)
    return np.stack([t, np.zeros_like(t), np.full_like(t, x), y, np.full_like(t, np.pi / 2),
                     np.full_like(t, 0.5), np.full_like(t, 0.5)], axis=1)


def test_ghost_cells_time_lost_and_collisions():
    terrain = field()
    traj = drive(10.0, 14.0)
    movers = walker_track()
    ref = np.array([[0.0, 0.0], [20.0, 0.0]])
    cell = np.array([[9.05, 0.05]])          # where the walker crossed the route (at t = 11 s), 4 m ahead
    beside = np.array([[9.05, 2.95]])        # where it is from t = 14 s on
    elsewhere = np.array([[2.05, -1.05]])    # never covered by it: a static obstacle's cell, not a ghost
    # it covers the cell (box grown by ghost_margin_m: 1 m from its centre) until t = 12.05 s
    lethal = [(11.5, cell), (13.5, np.vstack([cell, elsewhere])), (20.0, np.vstack([beside, elsewhere]))]
    p = MetricParams()
    m = evaluate_trial(terrain, traj, ref, [{"t": 39.0, "type": "GOAL_REACHED", "detail": ""}], 60.0, p,
                       movers=movers, lethal=lethal)
    assert m.ghost_cells == 1 and m.collisions == 0 and m.success     # the 13.5 s sample: 1.45 s after it left
    # the vehicle stands at x = 5 from t = 10 s: in view (4 m) and seen free since it left
    assert abs(m.time_lost_s - 4.0) < 0.25
    lethal[1] = (12.8, lethal[1][1])          # 0.75 s after it left: still within the grace
    assert evaluate_trial(terrain, traj, ref, [], 60.0, p, movers=movers, lethal=lethal).ghost_cells == 0
    terrain.hazard[40:60, 143:145] = True      # a static hazard next to that cell: its inflation, not a ghost
    assert evaluate_trial(terrain, traj, ref, [], 60.0, p, movers=movers,
                          lethal=[(13.5, cell)]).ghost_cells == 0
    hit = evaluate_trial(field(), traj, ref, [{"t": 12.0, "type": "COLLISION", "detail": "mover 0 walker 0"},
                                              {"t": 39.0, "type": "GOAL_REACHED", "detail": ""}], 60.0, p)
    assert hit.collisions == 1 and hit.reached_goal and not hit.success
    assert hit.ghost_cells is None and hit.time_lost_s is None          # no movers recorded
    # the recording's flat arrays round-trip
    rec = {"movers": movers, "lethal_t": np.array([t for t, _ in lethal]),
           "lethal_n": np.array([len(xy) for _, xy in lethal]),
           "lethal_xy": np.vstack([xy for _, xy in lethal]).astype(np.float32)}
    back = mover_inputs(rec)
    assert len(back["lethal"]) == 3 and np.allclose(back["lethal"][2][1], lethal[2][1])
    assert mover_inputs({"movers": np.zeros((0, 7))}) == {}


def test_ghost_cells_count_only_cells_seen_free_again():
    """A lethal cell the walker left is a ghost only where the LiDAR has seen it free for ghost_grace_s: not
    behind a wall, not beyond ghost_view_range_m, not within the blind zone, not behind another body."""
    traj, p = drive(10.0, 14.0), MetricParams()
    movers = walker_track()
    cell = np.array([[9.05, 0.05]])
    assert ghost_cells(field(), movers, [(13.5, cell)], p, traj) == 1
    assert ghost_cells(field(), movers, [(13.5, cell)], p) == 1          # without a trajectory: not checked
    walled = field()
    walled.height[:, 110:112] = 1.0                                       # x 6-6.2: a 1 m wall between
    assert ghost_cells(walled, movers, [(13.5, cell)], p, traj) == 0
    assert ghost_cells(field(), walker_track(22.0), [(13.5, np.array([[22.05, 0.05]]))], p, traj) == 0  # 17 m
    assert ghost_cells(field(), walker_track(6.0), [(13.5, np.array([[6.05, 0.05]]))], p, traj) == 0   # 1 m
    # seen only at the sample, not ghost_grace_s before (a body stood in the line of sight until 13.2 s)
    t = np.arange(0.0, 13.2, 0.1)
    screen = np.stack([t, np.ones_like(t), np.full_like(t, 7.0), np.zeros_like(t), np.zeros_like(t),
                       np.full_like(t, 0.5), np.full_like(t, 0.5)], axis=1)
    both = np.vstack([movers, screen, [[13.2, 1.0, 7.0, 10.0, 0.0, 0.5, 0.5]]])
    assert ghost_cells(field(), both, [(13.5, cell)], p, traj) == 0
    assert ghost_cells(field(), both, [(14.5, cell)], p, traj) == 1      # 1.3 s after the screen left
    # cells_in_view directly: the sensor at (5.15, 0) from t = 10 s; the screen at (7, 0) hides (8, 0)
    pts = np.array([[9.05, 0.05], [9.05, 5.0], [30.0, 0.0], [6.0, 0.0], [8.0, 0.0]])
    assert cells_in_view(field(), traj, np.zeros((0, 7)), 12.0, pts, p).tolist() == [True, True, False, False, True]
    assert cells_in_view(field(), traj, screen, 12.0, pts, p).tolist() == [False, True, False, False, False]


def test_the_worst_ghost_sample_says_which_body_left_them_and_when():
    """worst_ghosts (what `report ghosts` prints): the sample with the most ghost cells, each with the body that
    covered it last and how long before; the walker left the route's cell at 12.05 s (box grown by
    ghost_margin_m), a second body at x 11 covered its cell until 10.9 s and left."""
    traj, p = drive(10.0, 14.0), MetricParams()
    t = np.arange(0.0, 11.0, 0.1)
    other = np.stack([t, np.full_like(t, 7.0), np.full_like(t, 11.0), np.full_like(t, -1.0), np.zeros_like(t),
                      np.full_like(t, 0.5), np.full_like(t, 0.5)], axis=1)
    movers = np.vstack([walker_track(), other, [[11.0, 7.0, 11.0, 30.0, 0.0, 0.5, 0.5]]])   # then it leaves
    cell, cell2 = np.array([[9.05, 0.05]]), np.array([[11.05, -1.05]])
    g = worst_ghosts(field(), movers, [(12.5, np.vstack([cell2])), (13.5, np.vstack([cell, cell2])), (14.0, cell)],
                     p, traj)
    assert g.t == 13.5 and len(g.xy) == 2 and g.body.tolist() == [0, 7]
    assert np.allclose(g.since_s, [13.5 - 12.0, 13.5 - 10.9], atol=0.11)
    assert ghost_cells(field(), movers, [(13.5, np.vstack([cell, cell2]))], p, traj) == 2
    none = worst_ghosts(field(), movers, [(11.5, cell)], p, traj)    # still within its grace
    assert len(none.xy) == 0 and np.isnan(none.t)

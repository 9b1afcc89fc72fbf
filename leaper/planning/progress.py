"""How directly a plan moves the target towards the goal, around the walls: for choosing among planner.attempts.

Env 3's plans differ most in their first pushes: seed 0's KPIECE1 plan pushes the target right towards the
wall's gap at once and QS LeaPER learned it from S (0.50), seed 1's first pushes it left, away from the gap, and
neither seed 1's nor seed 0's learner learned it (0.00 each; docs/results.md, "the plan, swapped"). A straight-line
distance cannot tell these apart (the goal is behind the wall), so this module measures the target's *geodesic*
distance to the goal: the length of the shortest path of the target's centre that keeps clear of every wall by the
target's half-diagonal, on a grid over the table (8-connected, scipy's Dijkstra).

A plan's `progress_steps` are the steps it takes until its target has come a fraction (planner.progress_fraction,
default a quarter) of its geodesic distance nearer the goal. On Env 3's five QS plans that were trained on, the two
that QS LeaPER learned from S took 43 and 29 steps (seed 0's KPIECE1 and RRT plans, 0.50 and 0.39 from S) and the three it
did not took 64, 92 and 122 (seed 1's of 124 and 262 steps, seed 2's of 393; 0.00 each), while the steps of the plans
(217, 122 against 124, 262, 393) did not tell them apart. `planner.select=progress` keeps the solved attempt with the fewest
progress steps (fewest steps among equals); `steps` (the default) the one with the fewest steps. Tested forward on
Env 3 (8 attempts, seeds 0-2) it gave 0.26 / 0.81 / 0.00 from S against the seeds' own single plans' 0.50 / 0.00 / 0.00
(docs/results.md), so it is an option, not a default.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import distance_transform_edt
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from leaper.scene import TARGET, Scene, penetration

CELL = 0.01  # metres: grid resolution of the geodesic field


@dataclass(frozen=True)
class GeodesicField:
    """Geodesic distance to the goal of the target's centre, on a grid over the table."""

    x0: float
    y0: float
    cell: float
    distance: np.ndarray  # [nx, ny] metres (inf only where no cell reaches the goal)

    @classmethod
    def of(cls, scene: Scene, cell: float = CELL) -> "GeodesicField":
        x0, x1, y0, y1 = scene.table
        xs, ys = np.arange(x0, x1 + 1e-9, cell), np.arange(y0, y1 + 1e-9, cell)
        nx, ny = len(xs), len(ys)
        # A cell is free if a target of any yaw there keeps out of every wall: the disc of its half-diagonal
        # (as a 16-gon, a convex polygon for the separating-axis test) overlaps no wall.
        r = scene.cube_size / np.sqrt(2.0)
        a = np.linspace(0, 2 * np.pi, 16, endpoint=False)
        disc = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
        walls = scene.wall_polygons()
        free = np.ones((nx, ny), dtype=bool)
        for w in walls:
            lo, hi = w.min(0) - r, w.max(0) + r
            for i in np.nonzero((xs >= lo[0]) & (xs <= hi[0]))[0]:
                for j in np.nonzero((ys >= lo[1]) & (ys <= hi[1]))[0]:
                    if free[i, j] and penetration(disc + (xs[i], ys[j]), w) > 0:
                        free[i, j] = False
        index = np.arange(nx * ny).reshape(nx, ny)
        I, J = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
        rows, cols, lengths = [], [], []
        for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
            i2, j2 = I + di, J + dj
            ok = (i2 < nx) & (j2 >= 0) & (j2 < ny)
            ok[ok] &= free[I[ok], J[ok]] & free[i2[ok], j2[ok]]
            rows.append(index[ok])
            cols.append(index[ok] + di * ny + dj)
            lengths.append(np.full(int(ok.sum()), cell * np.hypot(di, dj)))
        rows, cols, lengths = map(np.concatenate, (rows, cols, lengths))
        graph = coo_matrix((lengths, (rows, cols)), shape=(nx * ny, nx * ny)).tocsr()
        # The search starts at the goal's cell or, for a goal nearer a wall than the half-diagonal, at the free cell
        # nearest to it (its distance added).
        goal = np.asarray(scene.goal)
        gi, gj = np.clip(np.rint((goal - (x0, y0)) / cell).astype(int), 0, [nx - 1, ny - 1])
        if not free[gi, gj]:
            _, (ni, nj) = distance_transform_edt(~free, return_indices=True)
            gi, gj = ni[gi, gj], nj[gi, gj]
        dist = dijkstra(graph, directed=False, indices=int(index[gi, gj])).reshape(nx, ny)
        dist += np.hypot(xs[gi] - goal[0], ys[gj] - goal[1])
        dist[~free] = np.inf
        # A target whose centre is nearer a wall than its half-diagonal (a face against the wall, as Env 3's plans
        # slide it) lies in a blocked cell: it gets the nearest reachable cell's distance plus the offset to it.
        reach = np.isfinite(dist)
        offset, (ni, nj) = distance_transform_edt(~reach, sampling=cell, return_indices=True)
        return cls(float(x0), float(y0), float(cell), dist[ni, nj] + offset)

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        """Geodesic distance [...] of target centres xy [..., 2] (the nearest grid cell's; off the table: its edge's)."""
        ij = np.rint((np.asarray(xy, dtype=np.float64) - (self.x0, self.y0)) / self.cell).astype(int)
        ij = np.clip(ij, 0, np.array(self.distance.shape) - 1)
        return self.distance[ij[..., 0], ij[..., 1]]


def progress_steps(field: GeodesicField, states: np.ndarray, fraction: float) -> int:
    """Steps of states [T+1, 4, 3] until the target's geodesic distance to the goal is first <= (1 - fraction) of
    its start's; T if it never is."""
    g = field(np.asarray(states)[:, TARGET, :2])
    reached = np.nonzero(g <= (1.0 - fraction) * g[0])[0]
    return int(reached[0]) if len(reached) else len(g) - 1

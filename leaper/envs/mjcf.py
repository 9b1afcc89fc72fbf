"""MuJoCo model generated from a Scene: full frictional contact among hand, cubes, wall and table.

- The hand is an SE(2) base (slide x, slide y, hinge yaw joints at the world origin, so qpos is the
  world pose) driven by velocity actuators: ctrl = the commanded SE(2) velocity. It floats 2 mm
  above the table and does not touch it (contype/conaffinity), as the planner's hand does.
- Cubes are free bodies resting on the table under gravity: pushing, sliding, friction and
  toppling are MuJoCo's full contact physics (condim 3: normal force plus tangential friction).
- Walls are static boxes of the world body.

Contact pairs are explicit (`<contact><pair>`; every geom has contype = conaffinity = 0), because
MuJoCo's automatic rule gives a pair of geoms the *larger* of their two frictions. Under the
paper's randomisation (each entity's friction ~ Normal(mu, 2 mu)) that rule made the wall-target
pair's friction exceed 1.0 in 70 % of Env 3 episodes (median 1.34, nominal 0.5), and a target
pushed along the wall stuck where the planner's model (pymunk, which multiplies the shapes'
coefficients; `PushingModel` uses square roots, so a pair gets the geometric mean) slid it. Here
a pair's sliding friction is the geometric mean sqrt(mu_a * mu_b) of its two entities' sampled
coefficients (`pair_friction`), written again after every randomisation draw.

Workspace bounds: the planner keeps every body's centre on the table (its state-space bounds).
In MuJoCo the hand's slide joints are limited to the same rectangle, and a rim of static boxes
that only the cubes touch stands half a cube outside each table edge, so an axis-aligned cube's
centre stops at the edge (a rotated one a little inside). Nothing leaves the table, and every
plan state is a reachable MuJoCo state.
"""

from __future__ import annotations

import mujoco
import numpy as np

from leaper.scene import BODIES, HAND, Scene

# No automatic collisions: every contact comes from an explicit pair (module doc).
_NOCOLLIDE = 'contype="0" conaffinity="0"'
_HAND_CLEARANCE = 0.002
_RIM_THICKNESS = 0.05
_PAIR_REST = "0.005 0.0001 0.0001"  # torsional and the two rolling frictions of every pair, as the geoms had


def pair_friction(mu_a, mu_b):
    """Sliding friction of a contact pair from its two entities' coefficients: the geometric mean,
    as the planner's pymunk model combines them (see the module doc)."""
    return np.sqrt(np.asarray(mu_a) * np.asarray(mu_b))


def contact_pairs(scene: Scene) -> list[tuple[str, str]]:
    """(geom1, geom2) names of every pair of geoms that may touch.

    hand-cube, hand-wall, cube-cube, cube-wall, cube-table and cube-rim; the hand floats above
    the table and stays inside it by its joint limits, so it touches neither table nor rim.
    """
    hands = [f"hand{i}" for i in range(len(scene.hand_boxes))]
    walls = [f"wall{i}" for i in range(len(scene.walls))]
    cubes = list(BODIES[1:])
    pairs = [(h, c) for h in hands for c in cubes] + [(h, w) for h in hands for w in walls]
    pairs += [(a, b) for i, a in enumerate(cubes) for b in cubes[i + 1:]]
    pairs += [(c, w) for c in cubes for w in [*walls, "table", *RIM]]
    return pairs


RIM = ("rim_xmin", "rim_xmax", "rim_ymin", "rim_ymax")


def _f(*xs: float) -> str:
    return " ".join(f"{x:.6g}" for x in xs)


def scene_mjcf(scene: Scene) -> str:
    c = scene.config
    ph = c.physics
    x0, x1, y0, y1 = scene.table
    s = scene.cube_size
    h = ph.hand_height
    boxes = scene.hand_boxes
    box_mass = c.hand.mass / len(boxes)
    hand_geoms = "\n".join(
        f'      <geom name="hand{i}" type="box" pos="{_f(b[0], b[1], _HAND_CLEARANCE + h / 2)}" '
        f'size="{_f(b[2] / 2, b[3] / 2, h / 2)}" mass="{box_mass:.6g}" friction="{c.hand.friction:.6g} 0.005 0.0001" '
        f'rgba="0.55 0.55 0.6 1" {_NOCOLLIDE}/>'
        for i, b in enumerate(boxes)
    )
    walls = "\n".join(
        f'    <geom name="wall{i}" type="box" pos="{_f(w[0], w[1], s / 2)}" size="{_f(w[2] / 2, w[3] / 2, s / 2)}" '
        f'euler="0 0 {w[4]:.6g}" friction="{c.table.friction:.6g} 0.005 0.0001" rgba="0.1 0.1 0.1 1" {_NOCOLLIDE}/>'
        for i, w in enumerate(scene.walls)
    )
    colours = {"target": "0.2 0.75 0.3 1", "cube2": "0.25 0.4 0.85 1", "cube3": "0.25 0.4 0.85 1"}
    cubes = "\n".join(
        f'    <body name="{name}" pos="{_f(pose[0], pose[1], s / 2)}" euler="0 0 {pose[2]:.6g}">\n'
        f'      <freejoint name="{name}_free"/>\n'
        f'      <geom name="{name}" type="box" size="{_f(s / 2, s / 2, s / 2)}" mass="{c.cubes.mass:.6g}" '
        f'friction="{c.cubes.friction:.6g} 0.005 0.0001" rgba="{colours[name]}" {_NOCOLLIDE}/>\n'
        f"    </body>"
        for name, pose in zip(BODIES[1:], scene.x_I[1:])
    )
    lim = scene.action_limits
    kv = ph.kv
    actuators = "\n".join(
        f'    <velocity name="v_{j}" joint="hand_{j}" kv="{kv[k]:.6g}" ctrlrange="{_f(-lim[k], lim[k])}" '
        f'forcerange="{_f(-ph.force_factor * kv[k] * lim[k], ph.force_factor * kv[k] * lim[k])}"/>'
        for k, j in enumerate(("x", "y", "yaw"))
    )
    gx, gy = scene.goal
    # The rim's inner faces stand half a cube outside the table edges (module doc).
    t, hz = _RIM_THICKNESS, s / 2
    off = s / 2 + t / 2
    w, d = (x1 - x0) + 2 * (s + t), (y1 - y0) + 2 * (s + t)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    rim_boxes = {"rim_xmin": (x0 - off, cy, t, d), "rim_xmax": (x1 + off, cy, t, d),
                 "rim_ymin": (cx, y0 - off, w, t), "rim_ymax": (cx, y1 + off, w, t)}
    rim = "\n".join(
        f'    <geom name="{n}" type="box" pos="{_f(bx, by, hz)}" size="{_f(sx / 2, sy / 2, hz)}" '
        f'friction="{c.table.friction:.6g} 0.005 0.0001" rgba="0.5 0.5 0.5 0.15" {_NOCOLLIDE}/>'
        for n, (bx, by, sx, sy) in rim_boxes.items()
    )
    nominal = {"table": c.table.friction, **{r: c.table.friction for r in RIM}, **{n: c.cubes.friction for n in BODIES[1:]},
               **{f"hand{i}": c.hand.friction for i in range(len(boxes))}, **{f"wall{i}": c.table.friction for i in range(len(scene.walls))}}
    pairs = "\n".join(
        f'    <pair geom1="{a}" geom2="{b}" condim="3" friction="{_f(*[float(pair_friction(nominal[a], nominal[b]))] * 2)} {_PAIR_REST}"/>'
        for a, b in contact_pairs(scene)
    )
    return f"""<mujoco model="leaper_{scene.name}">
  <option timestep="{ph.timestep:.6g}" integrator="implicitfast" cone="pyramidal"/>
  <default><geom condim="3"/></default>
  <worldbody>
    <light pos="0.5 0.4 2" dir="0 0 -1"/>
    <geom name="table" type="plane" pos="{_f((x0 + x1) / 2, (y0 + y1) / 2, 0)}" size="{_f((x1 - x0) / 2, (y1 - y0) / 2, 0.05)}" friction="{c.table.friction:.6g} 0.005 0.0001" rgba="0.85 0.8 0.7 1" {_NOCOLLIDE}/>
{rim}
    <site name="goal" type="cylinder" pos="{_f(gx, gy, 0.0005)}" size="{_f(scene.goal_radius, 0.0005)}" rgba="0.2 0.8 0.3 0.4"/>
{walls}
    <body name="hand" pos="0 0 0">
      <joint name="hand_x" type="slide" axis="1 0 0" armature="{ph.hand_armature:.6g}" limited="true" range="{_f(x0, x1)}"/>
      <joint name="hand_y" type="slide" axis="0 1 0" armature="{ph.hand_armature:.6g}" limited="true" range="{_f(y0, y1)}"/>
      <joint name="hand_yaw" type="hinge" axis="0 0 1" armature="{ph.hand_armature:.6g}"/>
{hand_geoms}
    </body>
{cubes}
  </worldbody>
  <contact>
{pairs}
  </contact>
  <actuator>
{actuators}
  </actuator>
</mujoco>
"""


class ModelLayout:
    """Addresses of the Scene's bodies inside the generated MjModel (qpos/qvel slices, geoms)."""

    def __init__(self, model: mujoco.MjModel):
        self.hand_qpos = np.array([model.jnt_qposadr[model.joint(f"hand_{j}").id] for j in ("x", "y", "yaw")])
        self.cube_qpos = [int(model.jnt_qposadr[model.joint(f"{n}_free").id]) for n in BODIES[1:]]
        self.cube_bodies = [model.body(n).id for n in BODIES[1:]]
        self.hand_dof = np.array([model.jnt_dofadr[model.joint(f"hand_{j}").id] for j in ("x", "y", "yaw")])
        self.cube_dof = [int(model.jnt_dofadr[model.joint(f"{n}_free").id]) for n in BODIES[1:]]
        self.nq, self.nv = model.nq, model.nv

    def read_states(self, qpos: np.ndarray) -> np.ndarray:
        """SE(2) C-states [..., 4, 3] from qpos [..., nq]; a cube's yaw is its heading in the table plane."""
        qpos = np.asarray(qpos)
        out = np.empty(qpos.shape[:-1] + (len(BODIES), 3))
        out[..., HAND, :] = qpos[..., self.hand_qpos]
        for k, a in enumerate(self.cube_qpos, start=1):
            w, x, y, z = (qpos[..., a + 3 + i] for i in range(4))
            out[..., k, 0] = qpos[..., a]
            out[..., k, 1] = qpos[..., a + 1]
            out[..., k, 2] = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        return out

    def read_velocities(self, qvel: np.ndarray) -> np.ndarray:
        """SE(2) velocities [..., 4, 3] (vx, vy, wz) from qvel [..., nv]: a free joint's linear velocity is in the world
        frame and its angular velocity in the body's, whose z is the world's for a cube flat on the table."""
        qvel = np.asarray(qvel)
        out = np.empty(qvel.shape[:-1] + (len(BODIES), 3))
        out[..., HAND, :] = qvel[..., self.hand_dof]
        for k, a in enumerate(self.cube_dof, start=1):
            out[..., k, :] = qvel[..., [a, a + 1, a + 5]]
        return out

    def write_state(self, qpos: np.ndarray, state: np.ndarray, cube_size: float) -> None:
        """Write one C-state [4, 3] into qpos: cubes resting flat on the table."""
        qpos[self.hand_qpos] = state[HAND]
        for k, a in enumerate(self.cube_qpos, start=1):
            qpos[a : a + 3] = (state[k, 0], state[k, 1], cube_size / 2)
            qpos[a + 3 : a + 7] = (np.cos(state[k, 2] / 2), 0.0, 0.0, np.sin(state[k, 2] / 2))


def build_model(scene: Scene) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(scene_mjcf(scene))

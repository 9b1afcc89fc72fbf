"""The planner's physics model: one control step of the hand pushing cubes, in a 2-D pymunk world.

The world is the Scene seen from above (identical footprints and poses): the hand is a kinematic
body (its boxes as one body) driven by the SE(2) world-frame velocity of the control; the target
and the two cubes are dynamic boxes; walls are static. There is no gravity; table friction is a
`PivotJoint` + `GearJoint` per cube to the static body with `max_bias=0` and the Coulomb limits
mu*m*g (force) and mu*m*g*r_eff (torque) as `max_force`, so they act as capped friction, not springs.

Contact models (`planner.contact`), the paper's Fig. 7:
- `quasistatic`: pushing in the engine with inertia switched off at contact loss. A cube that is not
  touched by the hand (or by a cube the hand touches) has its velocity zeroed after every substep,
  and every body starts every control step at rest (the C-state has no velocities). We approximate
  the paper's limit-surface model in the engine, rather than analytically, because multi-object
  pushing (hand -> cube -> cube, cube against wall) comes for free from the contact solver.
- `weld`: at the first contact of hand and target, the target is pushed out of penetration and fixed
  rigidly to the hand (a post-step callback: the space is locked inside collision callbacks). A
  C-state does not say whether the target is welded, so "welded" is read from the geometry: hand
  and target closer than `WELD_GAP` are welded. A welded target stays touching, so this is exact.
- `dynamic`: ordinary frictional dynamics inside each control step (bodies still start at rest,
  as the state has no velocities; with table friction 0.5 a cube stops within ~0.05 s anyway).

Exact restore: a reused pymunk Space carries cached contacts and replays differently with history
(measured with pymunk 7.4 in multi-contact quasi-static pushing: only 22 of 45 plans replayed to
the goal even with contacts cleared between calls; a brand-new Space per call replayed 10 of 10). So every control step that may touch a cube runs in a brand-new Space
built from pre-computed shape parameters; a step that cannot touch any cube (the hand's swept
bounding circle stays clear of every cube's) is computed analytically, which is also exact. Only
cubes that the step can reach are built into the Space; the others cannot move. All of it is a
pure function of (state, control), so a replay of the controls reproduces the plan bit for bit.
"""

from __future__ import annotations

import math

import pymunk
from pymunk._chipmunk_cffi import lib as _cp

from leaper.planning.geometry import box, box_distance, compose, penetration_depth, pose_transform, relative, wrap
from leaper.scene import PENETRATION_TOL, Scene

GRAVITY = 9.81
SLOP = 5e-4  # metres: pymunk's default 0.1 is meant for pixels
# Fraction of penetration left uncorrected after 1 s. Pymunk's default (0.1^60 per 1/60 s... i.e.
# ~0.0018) corrects only 6 % per 10 ms substep; as every control step starts with the cubes at
# rest, the hand then sinks ~2 mm deeper into a pushed cube each step. 1e-60 corrects 75 % per
# substep and holds a pushed cube at the slop (0.5 mm), measured.
COLLISION_BIAS = 1e-60
WELD_GAP = 1e-3  # hand and target this close (or touching) are welded
# The planner refuses a little less penetration than the Scene does, so every planned state
# also passes Scene.check_state.
PLAN_PENETRATION_TOL = 0.75 * PENETRATION_TOL
REACH_MARGIN = 0.01  # metres of safety when deciding which cubes a control step can reach
# Mean distance from the centre of a square of side s to its points, / s: the lever arm of
# uniformly distributed table friction, so the friction torque limit is mu*m*g*R_EFF*s.
R_EFF = (math.sqrt(2) + math.log(1 + math.sqrt(2))) / 6
_HAND_T, _CUBE_T, _WALL_T = 1, 2, 3
_ZERO = (0.0, 0.0)


class _StepContacts:
    """Contact bookkeeping of one control step (a fresh object per step: a Space that is garbage-
    collected later still fires `separate` callbacks, and they must not touch a later step)."""

    __slots__ = ("hand", "pairs", "weld_arbiter")

    def __init__(self, n: int):
        self.hand = [0] * n  # number of touching (hand shape, cube) pairs per cube
        self.pairs: dict[tuple[int, int], int] = {}  # touching cube pairs
        self.weld_arbiter = None


class PushingModel:
    """One control step of the planner's physics: `step(state, control, dt) -> (state, valid)`.

    `state` is a flat sequence of 12 floats (x, y, yaw of hand, target, cube 2, cube 3); flat
    Python floats because this runs ~10^4 times per second inside OMPL's callbacks.
    """

    def __init__(self, scene: Scene, contact: str, substeps: int, clearance: float = 0.0, rim: bool = False):
        c = scene.config
        self.scene = scene
        self.contact = contact
        self.substeps = int(substeps)
        self.simulated = 0  # control steps that needed the engine (the others moved freely)
        self.hand_boxes = [box(*b) for b in scene.hand_boxes]
        s = scene.cube_size
        self.cube_verts = box(0.0, 0.0, s, s)
        self.cube_mass = float(c.cubes.mass)
        self.cube_moment = pymunk.moment_for_box(self.cube_mass, (s, s))
        mu_table = float(c.table.friction)
        self.friction_force = mu_table * self.cube_mass * GRAVITY
        self.friction_torque = self.friction_force * R_EFF * s
        # pymunk multiplies the two shapes' friction; square roots make hand-cube contact use
        # their geometric mean (= MuJoCo's max for equal values).
        self.hand_friction = math.sqrt(c.hand.friction)
        self.cube_friction = math.sqrt(c.cubes.friction)
        self.wall_verts = [
            [tuple(p) for p in poly] for poly in scene.wall_polygons()
        ]
        self.walls = scene.walls
        # Bounding circles about each body's centre, for the reach and validity pre-tests.
        self.hand_radius = max(math.hypot(x, y) for corners in self.hand_boxes for x, y in corners)
        self.cube_radius = s / math.sqrt(2)
        # (centre x, centre y, cos yaw, sin yaw, half size x, half size y): point-to-wall distances
        self.wall_frames = [
            (w[0], w[1], math.cos(w[4]), math.sin(w[4]), w[2] / 2, w[3] / 2) for w in self.walls
        ]
        x0, x1, y0, y1 = scene.table
        self.table = (x0, x1, y0, y1)
        # Query shapes that belong to no Space: geometry tests (penetration, weld contact) on
        # them are pure functions of the poses given to `update`.
        self._q_hand = [pymunk.Poly(None, b) for b in self.hand_boxes]
        self._q_cube = [pymunk.Poly(None, self.cube_verts) for _ in range(3)]
        self._q_target_weld = pymunk.Poly(None, self.cube_verts, radius=WELD_GAP)
        # Footprints inflated by the farthest a point of the hand (or of a welded target) can
        # travel in one control step at the action limits: the reach test of `_reach`.
        vmax = math.hypot(*scene.action_limits[:2])
        wmax = float(scene.action_limits[2])
        group_radius = self.hand_radius + 2 * self.cube_radius
        self.reach_inflation = (vmax + wmax * group_radius) * scene.control_dt + REACH_MARGIN
        self._q_reach_hand = [pymunk.Poly(None, b, radius=self.reach_inflation) for b in self.hand_boxes]
        self._q_reach_target = pymunk.Poly(None, self.cube_verts, radius=self.reach_inflation)
        self._q_walls = [pymunk.Poly(None, w) for w in self.wall_verts]
        # planner.clearance: cubes must stay this far from every wall (walls inflated by a rounded
        # margin of that radius, so the test is the exact Euclidean distance). A plan that slides
        # the target along a wall relies on that wall's friction, which the 2-D model knows only
        # nominally; MuJoCo under randomised physics then often sticks there. The hand may touch
        # walls: it is velocity-servoed and does not depend on sliding.
        self.clearance = float(clearance)
        # planner.rim: MuJoCo's rim (leaper/envs/mjcf.py) stands half a cube outside each table edge, where the
        # planner only bounds centres to the table; with rim=True a cube also keeps `clearance` from the rim, so a
        # plan does not slide the target along it either (off by default: the earlier plans).
        self.rim = bool(rim)
        self._half_cube = s / 2
        self._rim_inner = (x0 - s / 2 + self.clearance, x1 + s / 2 - self.clearance, y0 - s / 2 + self.clearance, y1 + s / 2 - self.clearance)
        self._q_walls_clear = [pymunk.Poly(None, w, radius=self.clearance) for w in self.wall_verts] if clearance > 0 else self._q_walls
        for q in {*self._q_walls, *self._q_walls_clear}:
            q.update(pymunk.Transform.identity())

    @classmethod
    def of(cls, scene: Scene, cfg) -> "PushingModel":
        """The model a `PlannerConfig` plans with."""
        return cls(scene, cfg.contact, cfg.substeps, cfg.clearance, cfg.rim)

    @classmethod
    def start_problem(cls, scene: Scene, cfg) -> str | None:
        """Why the planner (`PlannerConfig` cfg) cannot start from the scene's x_I, with the fix; None if it can."""
        problem = cls.of(scene, cfg).problem(list(scene.x_I.reshape(-1)))
        if problem is None:
            return None
        rim = ", planner.rim=true" if cfg.rim else ""
        fix = "lower planner.clearance" + (" or set planner.rim=false" if cfg.rim else "")
        return (f"the start configuration x_I of {scene.name} is invalid for the planner: {problem} "
                f"(planner.clearance={cfg.clearance:g} m{rim}); move the bodies in the scene file or {fix}")

    # --- geometry ----------------------------------------------------------------------------
    def _penetrates(self, a: pymunk.Shape, b: pymunk.Shape) -> bool:
        return penetration_depth(a, b) > PLAN_PENETRATION_TOL

    def welded(self, state) -> bool:
        """Whether the target is welded to the hand in this state (weld model only)."""
        hx, hy, hth, tx, ty, tth = state[0:6]
        if math.hypot(tx - hx, ty - hy) > self.hand_radius + self.cube_radius + WELD_GAP:
            return False
        q = self._q_target_weld
        q.update(pose_transform(tx, ty, tth))
        ht = pose_transform(hx, hy, hth)
        for h in self._q_hand:
            h.update(ht)
            if _cp.cpShapesCollide(h._shape, q._shape).count > 0:
                return True
        return False

    def problem(self, state, bodies=(0, 1, 2, 3)) -> str | None:
        """Why a state is invalid for planning (off the table, into a wall, bodies overlapping).

        `bodies` limits the test to pairs that involve those bodies (the others are known valid:
        a contact-free step moves only the hand, or the hand and a welded target).
        """
        x0, x1, y0, y1 = self.table
        for i in bodies:
            x, y = state[3 * i], state[3 * i + 1]
            if not (x0 <= x <= x1 and y0 <= y <= y1):
                return "off the table"
            if self.rim and i > 0:
                reach = (abs(math.cos(state[3 * i + 2])) + abs(math.sin(state[3 * i + 2]))) * self._half_cube
                r0, r1, s0, s1 = self._rim_inner
                if x - reach < r0 or x + reach > r1 or y - reach < s0 or y + reach > s1:
                    return "a cube within planner.clearance of the table's rim"
        radius = (self.hand_radius, self.cube_radius, self.cube_radius, self.cube_radius)
        shapes = [None] * 4  # query shapes of each body, posed on first use

        def posed(i):
            if shapes[i] is None:
                t = pose_transform(state[3 * i], state[3 * i + 1], state[3 * i + 2])
                shapes[i] = self._q_hand if i == 0 else [self._q_cube[i - 1]]
                for q in shapes[i]:
                    q.update(t)
            return shapes[i]

        for i in bodies:
            px, py = state[3 * i], state[3 * i + 1]
            margin = 0.0 if i == 0 else self.clearance
            walls = self._q_walls if i == 0 else self._q_walls_clear
            for q, (wx, wy, c, sn, hx, hy) in zip(walls, self.wall_frames):
                if box_distance(px - wx, py - wy, c, sn, hx, hy) < radius[i] + margin and any(self._penetrates(a, q) for a in posed(i)):
                    return "hand in a wall" if i == 0 else ("a cube in a wall" if margin == 0 else "a cube within planner.clearance of a wall")
            for j in range(4):
                if j == i or (j in bodies and j < i):
                    continue  # each pair once
                if math.hypot(px - state[3 * j], py - state[3 * j + 1]) < radius[i] + radius[j]:
                    if any(self._penetrates(a, b) for a in posed(i) for b in posed(j)):
                        return "bodies overlap"
        return None

    # --- one control step --------------------------------------------------------------------
    def step(self, state, vx: float, vy: float, wz: float, dt: float) -> tuple[list[float], bool]:
        """The state after holding hand velocity (vx, vy, wz) for dt seconds, and its validity."""
        state = list(state)
        hx, hy, hth = state[0], state[1], state[2]
        weld = self.contact == "weld" and self.welded(state)
        first = 1 if weld else 0  # a welded target moves with the hand, not by contact
        involved = self._reach(state, vx, vy, wz, dt, weld, first)
        if involved:
            self.simulated += 1
            out = self._simulate(state, vx, vy, wz, dt, weld, involved)
        else:  # nothing within reach: the hand (and a welded target) move freely
            out = list(state)
            out[0], out[1], out[2] = hx + vx * dt, hy + vy * dt, wrap(hth + wz * dt)
            if weld:
                out[3:6] = compose(out[0:3], relative(state[0:3], state[3:6]))
            return out, self.problem(out, (0, 1) if weld else (0,)) is None
        return out, self.problem(out) is None

    def _reach(self, state, vx, vy, wz, dt, weld, first) -> list[int]:
        """The cubes this control step may touch; the others provably stay where they are.

        No point of the moving group (hand, plus a welded target) travels further than
        |v| dt + |w| dt R in a step (R: the group's radius about the hand's centre), so a cube
        farther than that from the group's footprint at the start cannot be touched. The
        footprint test uses query shapes inflated by that distance; a cube pushed by the group
        can reach another cube within twice the travel (circle test).
        """
        hx, hy = state[0], state[1]
        radius = self.hand_radius
        if weld:
            radius = max(radius, math.hypot(state[3] - hx, state[4] - hy) + self.cube_radius)
        travel = math.hypot(vx, vy) * dt + abs(wz) * dt * radius + REACH_MARGIN
        moving = self._q_reach_hand if travel <= self.reach_inflation else None
        if moving is not None:
            ht = pose_transform(hx, hy, state[2])
            for q in moving:
                q.update(ht)
            if weld:
                self._q_reach_target.update(pose_transform(state[3], state[4], state[5]))
                moving = moving + [self._q_reach_target]
        involved = []
        for k in range(first, 3):
            cx, cy = state[3 * k + 3], state[3 * k + 4]
            if math.hypot(cx - hx, cy - hy) >= radius + self.cube_radius + travel:
                continue
            if moving is not None:
                q = self._q_cube[k]
                q.update(pose_transform(cx, cy, state[3 * k + 5]))
                if not any(_cp.cpShapesCollide(m._shape, q._shape).count for m in moving):
                    continue
            involved.append(k)
        reach = 2 * self.cube_radius + 2 * travel
        grown = bool(involved)
        while grown:
            grown = False
            for k in range(first, 3):
                if k not in involved and any(
                    math.hypot(state[3 * k + 3] - state[3 * j + 3], state[3 * k + 4] - state[3 * j + 4]) < reach
                    for j in involved
                ):
                    involved.append(k)
                    grown = True
        return sorted(involved)

    def _simulate(self, state, vx, vy, wz, dt, weld, involved) -> list[float]:
        # Setters below go straight to Chipmunk (`_cp`): pymunk's Python properties and its
        # __setattr__ mixin cost more than building the world itself in this hot path.
        space = pymunk.Space()
        _cp.cpSpaceSetCollisionSlop(space._space, SLOP)
        _cp.cpSpaceSetCollisionBias(space._space, COLLISION_BIAS)
        static = space.static_body
        # Only walls that a built cube can reach this step (the kinematic hand passes through
        # static walls in pymunk anyway; validity refuses that).
        walls = [
            pymunk.Poly(static, verts)
            for verts, (wx, wy, c, sn, hx, hy) in zip(self.wall_verts, self.wall_frames)
            if any(
                box_distance(state[3 * k + 3] - wx, state[3 * k + 4] - wy, c, sn, hx, hy)
                < self.cube_radius + 2 * self.reach_inflation
                for k in involved
            )
        ]
        for w in walls:
            _set_shape(w, self.cube_friction, _WALL_T)
        hand = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        _set_pose(hand, state[0], state[1], state[2])
        hand_shapes = [pymunk.Poly(hand, b) for b in self.hand_boxes]
        for h in hand_shapes:
            _set_shape(h, self.hand_friction, _HAND_T)
        space.add(*walls, hand, *hand_shapes)
        bodies: dict[int, pymunk.Body] = {}
        shape_cube: dict[pymunk.Shape, int] = {}
        for k in involved:
            b = pymunk.Body(self.cube_mass, self.cube_moment)
            _set_pose(b, state[3 * k + 3], state[3 * k + 4], state[3 * k + 5])
            sh = pymunk.Poly(b, self.cube_verts)
            _set_shape(sh, self.cube_friction, _CUBE_T)
            # Table friction: velocity constraints to the static body with no position bias and
            # Coulomb-capped force / torque.
            pivot = pymunk.PivotJoint(static, b, (0, 0), (0, 0))
            gear = pymunk.GearJoint(static, b, 0.0, 1.0)
            for j, limit in ((pivot, self.friction_force), (gear, self.friction_torque)):
                _cp.cpConstraintSetMaxBias(j._constraint, 0.0)
                _cp.cpConstraintSetMaxForce(j._constraint, limit)
            space.add(b, sh, pivot, gear)
            bodies[k] = b
            shape_cube[sh] = k
        contacts = _StepContacts(3)
        _register_contacts(space, contacts, shape_cube, self.contact == "weld" and not weld, len(involved) > 1)

        # A welded target moves rigidly with the hand: kinematic, placed from the hand each substep.
        rel = None
        target_body = None
        if weld:
            target_body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            _set_pose(target_body, state[3], state[4], state[5])
            tsh = pymunk.Poly(target_body, self.cube_verts)
            _set_shape(tsh, self.cube_friction, 0)
            space.add(target_body, tsh)
            rel = relative(state[0:3], state[3:6])

        h = dt / self.substeps
        _cp.cpBodySetVelocity(hand._body, (vx, vy))
        _cp.cpBodySetAngularVelocity(hand._body, wz)
        quasistatic = self.contact == "quasistatic"
        cspace = space._space
        for i in range(self.substeps):
            if rel is not None:
                _carry(target_body, hand, rel, vx, vy, wz)
            if i == 0:
                space.step(h)  # the first step through pymunk's wrapper (it checks the bodies once) ...
            else:
                # ... the others straight into Chipmunk: the wrapper costs more than the step
                # itself here, and we register no post-step callbacks (the weld is applied
                # right after the step returns, the moment a post-step callback would run).
                _cp.cpSpaceStep(cspace, h)
            if contacts.weld_arbiter is not None and rel is None:
                target_body, rel = self._weld(space, bodies, contacts, hand)
            if quasistatic:
                pushed = [k for k in involved if contacts.hand[k] > 0]
                for (a, b), n in contacts.pairs.items():
                    if n > 0 and (a in pushed or b in pushed):
                        pushed += [a, b]
                for k, b in bodies.items():
                    if k not in pushed:
                        _cp.cpBodySetVelocity(b._body, _ZERO)
                        _cp.cpBodySetAngularVelocity(b._body, 0.0)
        if rel is not None:
            _carry(target_body, hand, rel, vx, vy, wz)
        out = list(state)
        hp = _cp.cpBodyGetPosition(hand._body)
        out[0], out[1], out[2] = hp.x, hp.y, wrap(_cp.cpBodyGetAngle(hand._body))
        if target_body is not None:
            out[3:6] = compose(out[0:3], rel)
        for k, b in bodies.items():
            p = _cp.cpBodyGetPosition(b._body)
            out[3 * k + 3], out[3 * k + 4], out[3 * k + 5] = p.x, p.y, wrap(_cp.cpBodyGetAngle(b._body))
        return out

    def _weld(self, space, bodies, contacts, hand):
        """Fix the target to the hand at first contact, pushed out of the penetration first."""
        tb = bodies.pop(0)
        normal, depth = contacts.weld_arbiter
        # The normal points from the hand into the target: move the target out along it.
        shift = max(0.0, depth - SLOP)
        tb.position = (tb.position.x + normal[0] * shift, tb.position.y + normal[1] * shift)
        tb.body_type = pymunk.Body.KINEMATIC
        for c in list(tb.constraints):
            space.remove(c)
        rel = relative((hand.position.x, hand.position.y, hand.angle), (tb.position.x, tb.position.y, tb.angle))
        return tb, rel


def _set_pose(body: pymunk.Body, x: float, y: float, yaw: float) -> None:
    _cp.cpBodySetPosition(body._body, (x, y))
    _cp.cpBodySetAngle(body._body, yaw)


def _set_shape(shape: pymunk.Shape, friction: float, collision_type: int) -> None:
    _cp.cpShapeSetFriction(shape._shape, friction)
    _cp.cpShapeSetCollisionType(shape._shape, collision_type)


def _register_contacts(space: pymunk.Space, contacts: _StepContacts, shape_cube: dict, weld_target: bool, pairs: bool) -> None:
    def hand_begin(arb, _space, _data):
        k = shape_cube.get(arb.shapes[1])
        if k is not None:
            contacts.hand[k] += 1
            if weld_target and k == 0 and contacts.weld_arbiter is None:
                ps = arb.contact_point_set
                depth = max(0.0, -min(p.distance for p in ps.points)) if ps.points else 0.0
                contacts.weld_arbiter = ((ps.normal.x, ps.normal.y), depth)

    def hand_separate(arb, _space, _data):
        k = shape_cube.get(arb.shapes[1])
        if k is not None:
            contacts.hand[k] -= 1

    def cube_begin(arb, _space, _data):
        a, b = shape_cube.get(arb.shapes[0]), shape_cube.get(arb.shapes[1])
        if a is not None and b is not None:
            key = (min(a, b), max(a, b))
            contacts.pairs[key] = contacts.pairs.get(key, 0) + 1

    def cube_separate(arb, _space, _data):
        a, b = shape_cube.get(arb.shapes[0]), shape_cube.get(arb.shapes[1])
        if a is not None and b is not None:
            key = (min(a, b), max(a, b))
            contacts.pairs[key] = contacts.pairs.get(key, 0) - 1

    space.on_collision(_HAND_T, _CUBE_T, begin=hand_begin, separate=hand_separate)
    if pairs:
        space.on_collision(_CUBE_T, _CUBE_T, begin=cube_begin, separate=cube_separate)


def _carry(target: pymunk.Body, hand: pymunk.Body, rel, vx: float, vy: float, wz: float) -> None:
    """Place a welded target rigidly on the hand, with the rigid-body velocity for its contacts."""
    hp = hand.position
    x, y, yaw = compose((hp.x, hp.y, hand.angle), rel)
    target.position = (x, y)
    target.angle = yaw
    target.velocity = (vx - wz * (y - hp.y), vy + wz * (x - hp.x))
    target.angular_velocity = wz

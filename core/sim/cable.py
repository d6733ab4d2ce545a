"""The cable: a 1-D MuJoCo flexcomp (discrete elastic rod) with physical parameters.

MuJoCo 4.x has no composite cable plugin; a 1-D ``flexcomp`` with ``<elasticity>`` is a discrete
elastic rod whose bending stiffness is exactly E I (I = pi r^4 / 4 from the radius). Stretching is
not part of the rod model, so the edges are held at their length by the flex edge equality.

The cable needs these global options, which :func:`configure_cable_options` sets:

- ``integrator="discrete"``: rod elasticity is integrated implicitly only by it;
- ``solver`` Newton (CG also works; PGS is not supported with flex);
- ``cone="elliptic"`` with ``impratio`` about 10, which finger grasps need to hold a flex rod.

Vertices are point masses on three slide joints; MuJoCo 4.0.1 does not compile joint damping on
them, and pinning a vertex to a mocap body requires zero elasticity damping, so hold the cable
through ``connect`` equalities or finger contact (or pin vertices to a static body, see
``pinned``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from core import validate
from core.errors import ParameterError

#: The planner's default bending stiffness EI in [N m^2] (core.planning.params.PlanParams).
DEFAULT_BENDING_STIFFNESS_NM2 = 6e-4
_DEFAULT_RADIUS_M = 0.002

#: Edge-equality solimp: near-hard rows, since soft-constraint stiffness scales with the tiny
#: vertex mass and the default (0.9, 0.95) lets a light cable stretch by several percent.
EDGE_SOLIMP = (0.99, 0.999, 0.001, 0.5, 2.0)
# Name of the flexcomp inside its attached sub-spec; the flex is "<name>/rod", its vertex bodies
# "<name>/rod_<i>" and twist bodies "<name>/rod_twist_<i>".
_ROD = "rod"


@dataclass(frozen=True)
class CableParams:
    """Physical parameters of a round cable, in SI units; defaults are a 1 m, 4 mm USB cable.

    Attributes:
        length_m: Cable length in [m].
        radius_m: Outer (jacket) radius in [m]; collisions use this radius.
        linear_density_kg_m: Mass per length in [kg/m]. A 4 mm USB 2.0 cable (four conductors,
            braid and PVC jacket) weighs about 20-35 g/m; 30 g/m is the planner's default.
        young_Pa: Effective Young's modulus in [Pa]; the default gives EI = 6e-4 N m^2, the
            planner's default (about 48 MPa, a soft PVC-jacketed bundle).
        poisson: Poisson's ratio, used for the torsional stiffness G = E / (2 (1 + nu)).
        damping_s: Rayleigh damping of the rod elasticity in [s] (damping = this times stiffness).
        friction: Sliding friction coefficient of the jacket.
        n_segments: Number of rod elements; each must be longer than the cable's diameter.
        edge_timeconst_s: solref time constant of the edge (inextensibility) equality in [s].
        edge_dampratio: solref damping ratio of the edge equality; about 3 keeps the edges from
            chattering when the cable is pressed against a clip's back wall.
    """

    length_m: float = 1.0
    radius_m: float = _DEFAULT_RADIUS_M
    linear_density_kg_m: float = 0.03
    young_Pa: float = DEFAULT_BENDING_STIFFNESS_NM2 / (math.pi * _DEFAULT_RADIUS_M**4 / 4.0)
    poisson: float = 0.4
    damping_s: float = 0.002
    friction: float = 0.3
    n_segments: int = 40
    edge_timeconst_s: float = 5e-4
    edge_dampratio: float = 3.0

    def __post_init__(self) -> None:
        validate.positive("length_m", self.length_m)
        validate.positive("radius_m", self.radius_m)
        validate.positive("linear_density_kg_m", self.linear_density_kg_m)
        validate.positive("young_Pa", self.young_Pa)
        validate.in_range("poisson", self.poisson, 0.0, 0.499)
        validate.non_negative("damping_s", self.damping_s)
        validate.non_negative("friction", self.friction)
        validate.at_least("n_segments", self.n_segments, 2)
        validate.positive("edge_timeconst_s", self.edge_timeconst_s)
        validate.positive("edge_dampratio", self.edge_dampratio)
        if self.segment_length_m <= self.diameter_m:
            longest = math.floor(self.length_m / self.diameter_m - 1e-9)
            raise ParameterError(
                f"cable elements must be longer than the diameter {self.diameter_m:g} m: "
                f"{self.n_segments} segments of {self.length_m:g} m are "
                f"{self.segment_length_m:g} m each; use n_segments <= {longest}"
            )

    @property
    def diameter_m(self) -> float:
        """Outer diameter in [m]."""
        return 2.0 * self.radius_m

    @property
    def segment_length_m(self) -> float:
        """Rest length of one rod element in [m]."""
        return self.length_m / self.n_segments

    @property
    def second_moment_m4(self) -> float:
        """Area moment of inertia I = pi r^4 / 4 of the round section in [m^4]."""
        return math.pi * self.radius_m**4 / 4.0

    @property
    def bending_stiffness_Nm2(self) -> float:
        """Bending stiffness EI in [N m^2]."""
        return self.young_Pa * self.second_moment_m4

    @property
    def mass_kg(self) -> float:
        """Total mass in [kg]."""
        return self.linear_density_kg_m * self.length_m

    def replace(self, **changes: object) -> CableParams:
        """Return a copy with ``changes`` applied (validated again)."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True, eq=False)
class CableHandle:
    """Names and rest data of a cable added to a spec; reads and sets its state in a model.

    Attributes:
        flex_name: Full name of the flex in the compiled model (with any attach prefix).
        vertex_body_names: Names of the bodies carrying the movable vertices, in vertex order;
            pinned vertices have no body of their own and are left out.
        layout_world: Vertex positions the cable was laid along in the world frame, (V, 3) [m].
        rest_world: Straight rest (zero-curvature) vertex positions in the world frame, (V, 3) [m].
        params: The cable's physical parameters.
    """

    flex_name: str
    vertex_body_names: tuple[str, ...]
    layout_world: np.ndarray
    rest_world: np.ndarray
    params: CableParams

    def flex_id(self, model: mujoco.MjModel) -> int:
        """Index of the cable's flex in ``model``."""
        index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_FLEX, self.flex_name)
        if index < 0:
            raise ParameterError(f"model has no flex named {self.flex_name!r}")
        return index

    def vertex_positions(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Current vertex positions in the world frame, (V, 3) [m] (after mj_forward / mj_step)."""
        fid = self.flex_id(model)
        start = model.flex_vertadr[fid]
        return data.flexvert_xpos[start : start + model.flex_vertnum[fid]].copy()

    def twist_dofs(self, model: mujoco.MjModel) -> np.ndarray:
        """Dof addresses of the rod's twist joints (the elements' spin about their axis), (K,)."""
        prefix = self.flex_name + "_twist"
        return np.array([model.jnt_dofadr[j] for j in range(model.njnt)
                         if model.joint(j).name.startswith(prefix)], dtype=int)

    def vertex_qpos_addresses(self, model: mujoco.MjModel) -> np.ndarray:
        """Qpos address of the first slide joint of each movable vertex body, (M,)."""
        ids = [model.body(n).id for n in self.vertex_body_names]
        return np.array([model.jnt_qposadr[model.body_jntadr[b]] for b in ids], dtype=int)

    def place(
        self, model: mujoco.MjModel, data: mujoco.MjData, points_world: np.ndarray | None = None
    ) -> None:
        """Put the cable at rest along ``points_world`` (V, 3) [m], default its layout.

        Writes the vertex slide joints' qpos (displacements from the straight rest line), zeroes
        the cable's velocities and twist angles, and runs mj_forward. Pinned vertices cannot be
        moved and must keep their rest position.
        """
        target = self.layout_world if points_world is None else np.asarray(points_world, float)
        if target.shape != self.rest_world.shape:
            raise ParameterError(
                f"cable placement needs {self.rest_world.shape} vertex positions, "
                f"got {target.shape}"
            )
        movable = self._movable_vertices(model)
        pinned = np.setdiff1d(np.arange(len(target)), movable)
        if pinned.size and not np.allclose(target[pinned], self.rest_world[pinned], atol=1e-9):
            raise ParameterError(f"pinned cable vertices {pinned.tolist()} cannot be moved")
        for vertex, adr in zip(movable, self.vertex_qpos_addresses(model), strict=True):
            data.qpos[adr : adr + 3] = target[vertex] - self.rest_world[vertex]
        for jid in self._own_joint_ids(model):
            data.qvel[model.jnt_dofadr[jid]] = 0.0
            if model.jnt_type[jid] == mujoco.mjtJoint.mjJNT_HINGE:
                data.qpos[model.jnt_qposadr[jid]] = 0.0
        mujoco.mj_forward(model, data)

    def _movable_vertices(self, model: mujoco.MjModel) -> np.ndarray:
        fid = self.flex_id(model)
        start = model.flex_vertadr[fid]
        bodies = model.flex_vertbodyid[start : start + model.flex_vertnum[fid]]
        own = {model.body(n).id for n in self.vertex_body_names}
        return np.array([i for i, b in enumerate(bodies) if b in own], dtype=int)

    def _own_joint_ids(self, model: mujoco.MjModel) -> list[int]:
        prefix = self.flex_name
        return [
            j
            for j in range(model.njnt)
            if model.body(model.jnt_bodyid[j]).name.startswith(prefix + "_")
        ]


def configure_cable_options(spec: mujoco.MjSpec, timestep_s: float) -> None:
    """Set the global options a flex cable needs (see the module docstring) and the timestep."""
    spec.option.timestep = validate.positive("timestep_s", timestep_s)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0


def resample_polyline(points: np.ndarray, length_m: float, count: int) -> np.ndarray:
    """``count`` points at equal arc-length steps along the first ``length_m`` of a polyline.

    Args:
        points: Polyline vertices, (N, 3) [m], N >= 2.
        length_m: Arc length to cover from the first point, in [m]; the polyline must be at
            least this long (a longer one is cut).
        count: Number of output points (>= 2), the first at ``points[0]``.

    Returns:
        (count, 3) positions [m].
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2 or not np.isfinite(pts).all():
        raise ParameterError(f"a cable polyline must be a finite (N >= 2, 3) array: {pts.shape}")
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    if arc[-1] < length_m * (1.0 - 1e-6):
        raise ParameterError(
            f"the cable polyline is {arc[-1]:.4f} m long, shorter than the cable ({length_m:g} m)"
        )
    s = np.linspace(0.0, length_m, count)
    return np.stack([np.interp(s, arc, pts[:, k]) for k in range(3)], axis=1)


def add_cable(
    spec: mujoco.MjSpec,
    params: CableParams,
    points_world: np.ndarray,
    *,
    name: str = "cable",
    pinned: tuple[int, ...] = (),
) -> CableHandle:
    """Add a cable to ``spec``'s world body, laid along ``points_world``.

    The flexcomp is built straight (its rest shape, zero curvature) from the polyline's first
    point towards its end, and :meth:`CableHandle.place` lays it along the resampled polyline;
    call it after compiling (and after every mj_resetData).

    Args:
        spec: The spec to add to; call :func:`configure_cable_options` on it too.
        params: Cable parameters.
        points_world: Polyline to lay the cable along, (N, 3) [m] in the world frame, at least
            ``params.length_m`` long; resampled to ``n_segments + 1`` vertices.
        name: Namespace of the cable: the flex is ``<name>/rod``, its vertex bodies
            ``<name>/rod_<i>`` (i the vertex index) and its twist bodies ``<name>/rod_twist_<i>``.
        pinned: Vertex indices fixed to the world at their rest position. Pinning two adjacent
            vertices clamps that end (position and angle, at the middle of the end edge).

    Returns:
        The handle to read the cable's vertices and place it.
    """
    count = params.n_segments + 1
    layout = resample_polyline(points_world, params.length_m, count)
    rest = _straight_rest(layout, params.length_m)
    for index in pinned:
        validate.in_range("pinned vertex index", index, 0, count - 1)
        layout[index] = rest[index]
    child = mujoco.MjSpec.from_string(_flexcomp_xml(_ROD, params, rest, tuple(sorted(pinned))))
    frame = spec.worldbody.add_frame()
    spec.attach(child, prefix=f"{name}/", frame=frame)
    movable = [i for i in range(count) if i not in set(pinned)]
    rod = f"{name}/{_ROD}"
    return CableHandle(
        flex_name=rod,
        vertex_body_names=tuple(f"{rod}_{i}" for i in movable),
        layout_world=layout,
        rest_world=rest,
        params=params,
    )


def _straight_rest(layout: np.ndarray, length_m: float) -> np.ndarray:
    """Vertices of a straight rod from ``layout[0]`` along the layout's chord (or first edge)."""
    chord = layout[-1] - layout[0]
    if np.linalg.norm(chord) < 0.05 * length_m:
        chord = layout[1] - layout[0]
    direction = chord / np.linalg.norm(chord)
    s = np.linspace(0.0, length_m, len(layout))
    return layout[0] + s[:, None] * direction


def _flexcomp_xml(name: str, p: CableParams, rest: np.ndarray, pinned: tuple[int, ...]) -> str:
    points = " ".join(f"{v:.9g}" for v in rest.ravel())
    elements = " ".join(f"{i} {i + 1}" for i in range(len(rest) - 1))
    solimp = " ".join(f"{v:g}" for v in EDGE_SOLIMP)
    pin = f'<pin id="{" ".join(map(str, pinned))}"/>' if pinned else ""
    # flexcomp's mass is divided evenly among its points.
    return f"""<mujoco><worldbody>
  <flexcomp name="{name}" type="direct" dim="1" radius="{p.radius_m:.9g}"
            mass="{p.mass_kg:.9g}" point="{points}" element="{elements}" rgba="0.8 0.1 0.1 1">
    <contact condim="3" friction="{p.friction:g} 0.005 0.0001" selfcollide="none"
             solref="{2 * p.edge_timeconst_s:g} 1" solimp="0.95 0.99 0.001"/>
    <edge equality="true" solref="{p.edge_timeconst_s:g} {p.edge_dampratio:g}"
          solimp="{solimp}"/>
    <elasticity young="{p.young_Pa:.9g}" poisson="{p.poisson:g}" damping="{p.damping_s:g}"/>
    {pin}
  </flexcomp>
</worldbody></mujoco>"""


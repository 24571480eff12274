"""The thesis's arm built in the peer multibody libraries, Pinocchio and Drake.

Our own Newton-Euler recursion (:mod:`ftcbook.arm.newton_euler`) and kinematics
(:mod:`ftcbook.arm.kinematics`) are cross-checked against, and timed next to, the same arm built
programmatically here: no URDF, one revolute joint about the local ``z`` of each link frame, frame
``i`` placed in frame ``i-1`` by ``R_FIXED[i-1]`` and ``arm.origins[i-1]`` (then ``R_z(q_i)``),
link ``i``'s mass at ``arm.com[i-1]`` with central inertia ``arm.inertia[i-1]``, gravity along
world ``-y``.

Drake's sign conventions differ from ours in one place: :meth:`CalcGravityGeneralizedForces`
returns the generalized *force* of gravity ``tau_g`` in ``M qdd + C = tau + tau_g``, so the gravity
torque of eq. (3.26) is ``G = -tau_g`` (:func:`drake_gravity` returns ``G``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    MultibodyForces,
    RevoluteJoint,
    RotationalInertia,
    SpatialInertia,
)
from pydrake.solvers import IpoptSolver, SnoptSolver, SolverOptions
from pydrake.systems.framework import Context

from ftcbook.arm.parameters import R_FIXED, ArmParameters
from ftcbook.book.checks import (
    as_batch,
    choice,
    instance,
    no_system_exit,
    positive,
    same_batch,
)

TOOL_FRAME = "tool"
"""Name of the Drake frame on link 3 at the tool point ``arm.origins[3]``."""

_Z = np.array([0.0, 0.0, 1.0])


def pinocchio_model(arm: ArmParameters) -> tuple[pin.Model, pin.Data]:
    """Build the arm as a Pinocchio model.

    Parameters
    ----------
    arm : ArmParameters
        Link geometry and mass properties.

    Returns
    -------
    model : pinocchio.Model
        Three ``JointModelRZ`` joints in series, joint ``i`` placed in its parent by
        ``SE3(R_FIXED[i-1], arm.origins[i-1])``; gravity ``(0, -arm.gravity, 0)``.
    data : pinocchio.Data
        Workspace for the algorithms (``rnea``, ``crba``, ``aba``, ...).
    """
    instance(arm, ArmParameters, "arm")
    model = pin.Model()
    model.gravity.linear = np.array([0.0, -arm.gravity, 0.0])
    parent = 0
    for i in range(3):
        placement = pin.SE3(R_FIXED[i], arm.origins[i])
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint_{i + 1}")
        inertia = pin.Inertia(float(arm.masses[i]), arm.com[i], arm.inertia[i])
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        parent = jid
    return model, model.createData()


def _spatial_inertia(mass: float, com: NDArray[np.float64],
                     inertia: NDArray[np.float64]) -> SpatialInertia:
    """Spatial inertia about the body origin from the mass, centre of mass and central inertia.

    pydrake 1.51 has no ``SpatialInertia.PointMass``; a zero central ``RotationalInertia`` passed to
    ``MakeFromCentralInertia`` gives the point mass.
    """
    J = inertia
    central = RotationalInertia(J[0, 0], J[1, 1], J[2, 2], J[0, 1], J[0, 2], J[1, 2])
    return SpatialInertia.MakeFromCentralInertia(mass, com, central)


def drake_plant(arm: ArmParameters) -> tuple[MultibodyPlant, Context]:
    """Build the arm as a finalized, continuous-time Drake ``MultibodyPlant``.

    Parameters
    ----------
    arm : ArmParameters
        Link geometry and mass properties.

    Returns
    -------
    plant : pydrake.multibody.plant.MultibodyPlant
        Bodies ``link_1`` .. ``link_3`` joined by ``RevoluteJoint`` s ``joint_1`` .. ``joint_3``
        about their ``z`` axes (joint 1's parent is the world frame), a frame :data:`TOOL_FRAME`
        on link 3 at ``arm.origins[3]``, gravity ``(0, -arm.gravity, 0)``, ``time_step=0``.
        Positions and velocities are ordered joint 1, 2, 3.
    context : pydrake.systems.framework.Context
        A default context of ``plant``.
    """
    instance(arm, ArmParameters, "arm")
    plant = MultibodyPlant(time_step=0.0)
    parent_frame = plant.world_frame()
    for i in range(3):
        body = plant.AddRigidBody(
            f"link_{i + 1}",
            _spatial_inertia(float(arm.masses[i]), arm.com[i], arm.inertia[i]),
        )
        X = RigidTransform(RotationMatrix(R_FIXED[i]), arm.origins[i])
        joint_parent = plant.AddFrame(FixedOffsetFrame(f"joint_{i + 1}_parent", parent_frame, X))
        plant.AddJoint(RevoluteJoint(f"joint_{i + 1}", joint_parent, body.body_frame(), _Z))
        parent_frame = body.body_frame()
    plant.AddFrame(FixedOffsetFrame(TOOL_FRAME, parent_frame, RigidTransform(arm.origins[3])))
    plant.mutable_gravity_field().set_gravity_vector(np.array([0.0, -arm.gravity, 0.0]))
    plant.Finalize()
    for i in range(3):
        joint = plant.GetJointByName(f"joint_{i + 1}")
        if joint.position_start() != i or joint.velocity_start() != i:  # pragma: no cover
            raise RuntimeError(f"Drake ordered joint_{i + 1} at position {joint.position_start()}")
    return plant, plant.CreateDefaultContext()


def _states(plant: MultibodyPlant, q: ArrayLike, qd: ArrayLike | None = None,
            qdd: ArrayLike | None = None) -> tuple[list[NDArray[np.float64]], bool]:
    instance(plant, MultibodyPlant, "plant")
    n = plant.num_positions()
    arrays = [as_batch(q, n, "q")]
    names = ["q"]
    for x, name in ((qd, "qd"), (qdd, "qdd")):
        if x is not None:
            arrays.append(as_batch(x, n, name))
            names.append(name)
    same_batch(*(a for a, _ in arrays), names=tuple(names))
    return [a for a, _ in arrays], arrays[0][1]


def _set(plant: MultibodyPlant, context: Context, q: NDArray[np.float64],
         qd: NDArray[np.float64] | None = None) -> None:
    plant.SetPositions(context, q)
    plant.SetVelocities(context, np.zeros_like(q) if qd is None else qd)


def drake_inverse_dynamics(plant: MultibodyPlant, context: Context, q: ArrayLike,
                           qd: ArrayLike, qdd: ArrayLike) -> NDArray[np.float64]:
    """Joint torques ``tau = M(q) qdd + V(q, qd) + G(q)`` computed by Drake, gravity included.

    Drake's documented pattern: the force elements (here only gravity) are gathered with
    ``CalcForceElementsContribution`` and passed to ``CalcInverseDynamics`` as applied forces,
    which it subtracts.

    Parameters
    ----------
    plant, context : MultibodyPlant, Context
        From :func:`drake_plant`; ``context`` is overwritten with each state.
    q, qd, qdd : array_like, shape (3,) or (B, 3)
        Joint angles (rad), rates (rad/s) and accelerations (rad/s^2).

    Returns
    -------
    ndarray, shape (3,) or (B, 3)
        Joint torques (N m).

    Raises
    ------
    ValueError
        If an input has the wrong shape, the batch sizes differ, or a value is not finite.
    """
    (qb, qdb, qddb), single = _states(plant, q, qd, qdd)
    forces = MultibodyForces(plant)
    tau = np.empty_like(qb)
    for k in range(len(qb)):
        _set(plant, context, qb[k], qdb[k])
        plant.CalcForceElementsContribution(context, forces)
        tau[k] = plant.CalcInverseDynamics(context, qddb[k], forces)
    return tau[0] if single else tau


def drake_mass_matrix(plant: MultibodyPlant, context: Context,
                      q: ArrayLike) -> NDArray[np.float64]:
    """Mass matrix ``M(q)`` from Drake's ``CalcMassMatrix``; ``(3, 3)`` or ``(B, 3, 3)``.

    Raises
    ------
    ValueError
        If ``q`` has the wrong shape or is not finite.
    """
    (qb,), single = _states(plant, q)
    M = np.empty((len(qb), qb.shape[1], qb.shape[1]))
    for k in range(len(qb)):
        _set(plant, context, qb[k])
        M[k] = plant.CalcMassMatrix(context)
    return M[0] if single else M


def drake_bias(plant: MultibodyPlant, context: Context, q: ArrayLike,
               qd: ArrayLike) -> NDArray[np.float64]:
    """Coriolis and centrifugal torques ``V(q, qd) = C(q, qd) qd`` from Drake's ``CalcBiasTerm``.

    Raises
    ------
    ValueError
        If an input has the wrong shape, the batch sizes differ, or a value is not finite.
    """
    (qb, qdb), single = _states(plant, q, qd)
    V = np.empty_like(qb)
    for k in range(len(qb)):
        _set(plant, context, qb[k], qdb[k])
        V[k] = plant.CalcBiasTerm(context)
    return V[0] if single else V


def drake_gravity(plant: MultibodyPlant, context: Context, q: ArrayLike) -> NDArray[np.float64]:
    """Gravity torques ``G(q)`` of eq. (3.26), i.e. minus Drake's ``CalcGravityGeneralizedForces``.

    Raises
    ------
    ValueError
        If ``q`` has the wrong shape or is not finite.
    """
    (qb,), single = _states(plant, q)
    G = np.empty_like(qb)
    for k in range(len(qb)):
        _set(plant, context, qb[k])
        G[k] = -plant.CalcGravityGeneralizedForces(context)
    return G[0] if single else G


def drake_tool_position(plant: MultibodyPlant, context: Context,
                        q: ArrayLike) -> NDArray[np.float64]:
    """World position of the :data:`TOOL_FRAME` origin; ``(3,)`` or ``(B, 3)``.

    Raises
    ------
    ValueError
        If ``q`` has the wrong shape or is not finite.
    """
    (qb,), single = _states(plant, q)
    tool = plant.GetFrameByName(TOOL_FRAME)
    p = np.empty_like(qb)
    for k in range(len(qb)):
        _set(plant, context, qb[k])
        p[k] = tool.CalcPoseInWorld(context).translation()
    return p[0] if single else p


_PLANTS: dict[tuple, MultibodyPlant] = {}


def _cached_plant(arm: ArmParameters) -> MultibodyPlant:
    """One Drake plant per distinct arm (keyed by value, not by ``id``, which can be reused)."""
    key = (arm.name, arm.gravity, arm.lengths.tobytes(), arm.masses.tobytes(), arm.com.tobytes(),
           arm.inertia.tobytes())
    if key not in _PLANTS:
        _PLANTS[key] = drake_plant(arm)[0]
    return _PLANTS[key]


_SOLVERS = {"snopt": SnoptSolver, "ipopt": IpoptSolver}


def drake_inverse_kinematics(arm: ArmParameters, p_target: ArrayLike, q0: ArrayLike,
                             solver: str = "snopt", tol: float = 1e-8) -> NDArray[np.float64]:
    """Joint angles that put the tool at ``p_target``, by Drake's ``InverseKinematics``.

    One ``AddPositionConstraint`` holds the tool point at ``p_target`` (lower bound = upper bound);
    the nonlinear program, with no cost, is solved from ``q0``, so the branch found is the one
    ``q0`` leads to. The plant is built once per arm and cached.

    Parameters
    ----------
    arm : ArmParameters
        Link geometry (masses play no part).
    p_target : array_like, shape (3,)
        Tool position in the world frame (m).
    q0 : array_like, shape (3,)
        Initial guess (rad).
    solver : {"snopt", "ipopt"}
        Drake's ``SnoptSolver`` or ``IpoptSolver``.
    tol : float
        The solver's feasibility tolerance (SNOPT's "Major feasibility tolerance", IPOPT's
        ``tol`` and ``constr_viol_tol``). SNOPT scales it: with ``1e-8`` the tool lands within
        about ``4e-7`` m of the target; IPOPT's constraint violation stays below ``tol``.
        A box of half-width ``1e-9`` m instead of the equality, or SNOPT tolerances below
        ``1e-8``, make SNOPT stop with "current point cannot be improved" (info 41) on a few
        targets in a hundred.

    Returns
    -------
    ndarray, shape (3,)
        Joint angles (rad), not wrapped: they may differ from a branch of
        :func:`ftcbook.arm.kinematics.inverse_kinematics` by multiples of ``2 pi``.

    Raises
    ------
    ValueError
        If ``p_target`` or ``q0`` is not a finite 3-vector, or ``solver`` is unknown.
    RuntimeError
        If the solver is unavailable or does not report success (e.g. unreachable target).
    """
    p, p_single = as_batch(p_target, 3, "p_target")
    q_init, q_single = as_batch(q0, 3, "q0")
    if not (p_single and q_single):
        raise ValueError("p_target and q0 must each be one point of shape (3,)")
    choice(solver, sorted(_SOLVERS), "solver")
    positive(tol, "tol")
    s = _SOLVERS[solver]()
    if not s.available() or not s.enabled():
        raise RuntimeError(f"Drake's {solver} solver is not available in this build")
    plant = _cached_plant(arm)
    ik = InverseKinematics(plant, with_joint_limits=False)
    ik.AddPositionConstraint(plant.GetFrameByName(TOOL_FRAME), np.zeros(3), plant.world_frame(),
                             p[0], p[0])
    options = SolverOptions()
    if solver == "snopt":
        options.SetOption(s.solver_id(), "Major feasibility tolerance", tol)
    else:
        options.SetOption(s.solver_id(), "tol", tol)
        options.SetOption(s.solver_id(), "constr_viol_tol", tol)
        options.SetOption(s.solver_id(), "print_level", 0)
    with no_system_exit(solver):
        result = s.Solve(ik.prog(), q_init[0], options)
    if not result.is_success():
        details = result.get_solver_details()
        code = getattr(details, "info", getattr(details, "status", None))
        raise RuntimeError(
            f"Drake's {solver} solver failed to reach p_target={p[0].tolist()} from "
            f"q0={q_init[0].tolist()}: {result.get_solution_result()} (solver code {code})"
        )
    return np.asarray(result.GetSolution(ik.q()), dtype=float)

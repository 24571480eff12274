"""The hierarchical reference governor (22) of the governor paper (Sec. 3, eqs. (18)-(27)).

Stoican, Petzke, Prodan & Streif (IFAC SAFEPROCESS 2018). The governor runs at the slow period
``N Delta`` on the slow model (18) (:mod:`ftcbook.governor.slow_model`), holds its input over the
``N`` fast samples (19), and keeps the mapped point (20)-(21) outside each FDI obstacle
``O^i = {zeta : H^i zeta <= h^i}`` of (17) (:mod:`ftcbook.governor.obstacles`). One step is a
:class:`ftcbook.governor.step.StepProblem`; :class:`Governor` holds the model, maps and polygons
of a design and solves a step by one of :data:`ftcbook.governor.config.METHODS`:

* ``'pointwise'``: (22c) with (20) at the slow samples, sequential facet QPs
  (:mod:`ftcbook.governor.pointwise`);
* ``'dual'``: (23)-(26) on every segment through the dual of the LP (25), one bilinear NLP
  (:mod:`ftcbook.governor.dual`);
* ``'mpcc_scholtes'``, ``'mpcc_snopt'``: (23)-(27), the paper's route, every LP (25) replaced by
  its KKT conditions (:mod:`ftcbook.governor.mpcc_route`).

``GovernorConfig.inflate`` enlarges the polygons by Remark 6's curvature bound
(:mod:`ftcbook.governor.curvature`); receding-horizon runs and their failure handling are in
:mod:`ftcbook.governor.runs`, the solver-independent certificate in
:mod:`ftcbook.governor.certificate`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ftcbook.fdi.design import FDIDesign
from ftcbook.governor.config import METHODS, GovernorConfig, Plan
from ftcbook.governor.curvature import curvature_bound
from ftcbook.governor.dual import dual_plan
from ftcbook.governor.fast_samples import inter_sample_maps
from ftcbook.governor.mpcc_route import MPCC_SOLVERS, mpcc_plan
from ftcbook.governor.obstacles import governor_obstacles, polytope_vertices
from ftcbook.governor.pointwise import pointwise_plan
from ftcbook.governor.slow_model import mapped_point_matrices, slow_model
from ftcbook.governor.step import step_problem, tracking_cost


class Governor:
    """The slow-rate reference governor (22) with point-wise or segment exclusion.

    Parameters
    ----------
    design : FDIDesign
        FDI design giving ``Theta``, ``Phi`` and the obstacles of (17).
    config : GovernorConfig

    The solve methods take ``x0`` (n,), the targets ``r_x`` (Np, n) ``r_1..r_Np`` and ``r_u``
    (Np, m) ``u^r_0..u^r_{Np-1}``, a warm start ``U_warm`` (Np, m) (default ``r_u``), the
    previous applied mapped point ``xi_prev`` (S, p tau), input ``u_prev`` (m,) and state
    ``x_prev`` (n,) (needed with ``config.fast_samples``), and return a
    :class:`ftcbook.governor.config.Plan`.
    """

    def __init__(self, design: FDIDesign, config: GovernorConfig | None = None) -> None:
        self.design = design
        self.config = config or GovernorConfig()
        c = self.config
        self.model = slow_model(design.A, design.B, c.N)
        self.theta, self.phi = mapped_point_matrices(design, c.N)
        if c.inflate == "a_priori":
            delta = curvature_bound(design, self.model, c.u_bound, c.x_bound, c.du_bound)
        else:
            delta = np.broadcast_to(np.asarray(c.inflate, dtype=float), (design.n_sensors,))
        self.inflation = np.array(delta, dtype=float)
        self.obstacles = governor_obstacles(design, c.n_directions, self.inflation)
        self.vertices = tuple(polytope_vertices(P) for P in self.obstacles)
        self.fast = inter_sample_maps(design, self.model) if c.fast_samples else ()

    def cost(self, x0: ArrayLike, U: ArrayLike, r_x: ArrayLike, r_u: ArrayLike) -> float:
        """Cost (22a) of the plan ``U`` (:func:`ftcbook.governor.step.tracking_cost`)."""
        return tracking_cost(self.model, x0, U, r_x, r_u, self.config.Q, self.config.R)

    def solve_pointwise(self, x0: ArrayLike, r_x: ArrayLike, r_u: ArrayLike,
                        U_warm: ArrayLike | None = None, xi_prev: ArrayLike | None = None,
                        u_prev: ArrayLike | None = None, x_prev: ArrayLike | None = None) -> Plan:
        """Governor (22) with (20) at the slow samples ``xi_0..xi_{Np-1}`` (sequential QP,
        :func:`ftcbook.governor.pointwise.pointwise_plan`). ``xi_prev`` is unused here (the
        point-wise method does not look at segments) but checked."""
        step = step_problem(self, x0, r_x, r_u, xi_prev, u_prev, x_prev=x_prev)
        return pointwise_plan(step, self.config, U_warm)

    def solve_dual(self, x0: ArrayLike, r_x: ArrayLike, r_u: ArrayLike,
                   U_warm: ArrayLike | None = None, xi_prev: ArrayLike | None = None,
                   u_prev: ArrayLike | None = None, x_prev: ArrayLike | None = None) -> Plan:
        """Governor (22) with the segment exclusion (23) via the dual of (25) (bilinear NLP,
        :func:`ftcbook.governor.dual.dual_plan`)."""
        step = step_problem(self, x0, r_x, r_u, xi_prev, u_prev, x_prev=x_prev)
        return dual_plan(step, self.config, self.vertices, U_warm)

    def solve_mpcc(self, x0: ArrayLike, r_x: ArrayLike, r_u: ArrayLike,
                   U_warm: ArrayLike | None = None, xi_prev: ArrayLike | None = None,
                   u_prev: ArrayLike | None = None, solver: str = "scholtes",
                   x_prev: ArrayLike | None = None) -> Plan:
        """Governor (22) with the segment exclusion (23) via the KKT conditions (27) of (25)
        (an MPCC solved by ``solver`` ``'scholtes'`` or ``'snopt'``,
        :func:`ftcbook.governor.mpcc_route.mpcc_plan`).

        Raises
        ------
        ValueError
            On bad shapes or an unknown ``solver``.
        """
        if solver not in MPCC_SOLVERS:
            raise ValueError(f"solver must be 'scholtes' or 'snopt'; got {solver!r}")
        step = step_problem(self, x0, r_x, r_u, xi_prev, u_prev, x_prev=x_prev)
        return mpcc_plan(step, self.config, solver, U_warm)

    def solve(self, method: str, *args, **kwargs) -> Plan:
        """Dispatch to :meth:`solve_pointwise`, :meth:`solve_dual` or :meth:`solve_mpcc`
        (``'mpcc_scholtes'``, ``'mpcc_snopt'``)."""
        if method == "pointwise":
            return self.solve_pointwise(*args, **kwargs)
        if method == "dual":
            return self.solve_dual(*args, **kwargs)
        if method == "mpcc_scholtes":
            return self.solve_mpcc(*args, solver="scholtes", **kwargs)
        if method == "mpcc_snopt":
            return self.solve_mpcc(*args, solver="snopt", **kwargs)
        raise ValueError(f"method must be one of {METHODS}; got {method!r}")

"""IPOPT on the receding horizon's windows: the like-for-like peer of the compiled window.

The window problem of :func:`~ftcbook.replanning.receding_horizon.receding_horizon` — J (5.47)
of the closed loop (5.29) over ``n`` inner samples from the current error ``e0``, with the
disturbance estimate ``d_hat`` held, the first offset pinned where the loop has committed it —
posed once per window length as a CasADi ``nlpsol`` (IPOPT) whose parameters are ``e0``,
``d_hat`` and the pinned offset, so that building the solver (symbolic unrolling, IPOPT's
set-up) is paid once, apart from the solves, as it is for :class:`~ftcbook.replanning.nlp.
CompiledWindow`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import choice, instance, integer, positive
from ftcbook.compiler import compiler
from ftcbook.replanning.discrete_tsm import DiscreteTSM
from ftcbook.replanning.nlp import NLPFailed, _unroll

_SOLVED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass(frozen=True)
class IpoptWindowSolution:
    """IPOPT's answer on one window: offsets ``(n_slow, axes)``, J, iterations, wall time (s)."""

    dr: NDArray[np.float64]
    cost: float
    iterations: int
    seconds: float
    """Wall-clock time of the solve call alone (the solver was built before)."""


def _finite(x: ArrayLike, shape: tuple[int, ...], name: str) -> NDArray[np.float64]:
    a = np.asarray(x, dtype=float)
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}; got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} must be finite")
    return a


class WindowIPOPT:
    """IPOPT on the window of ``n`` inner samples, built once; :meth:`solve` per outer step.

    ``pinned`` selects the window whose first offset is held (a parameter, not a variable: the
    decision variables are the free offsets only). ``tol`` is IPOPT's optimality tolerance;
    for this unconstrained program it bounds ``max |∂J/∂Δr|``, as ``gtol`` does for ours.
    ``hessian`` is IPOPT's ``hessian_approximation``: ``'limited-memory'`` (quasi-Newton, as
    ours) or ``'exact'`` (CasADi's second derivatives). ``jit=True`` has CasADi generate J and
    its derivatives to C and compile them with the system compiler (``-O3 -march=native``, as
    :class:`~ftcbook.replanning.nlp.CompiledWindow`), instead of interpreting them: seconds to
    build, not cached. ``build_seconds`` is the set-up time.

    Raises
    ------
    RuntimeError
        If ``jit`` is asked for and there is no C compiler.
    """

    def __init__(self, tsm: DiscreteTSM, n: int, period: int, axes: int, *, pinned: bool,
                 tol: float = 1e-6, max_iter: int = 200,
                 hessian: str = "limited-memory", jit: bool = False) -> None:
        import casadi as ca

        t0 = time.perf_counter()
        instance(tsm, DiscreteTSM, "tsm")
        self.n, self.period = integer(n, "n", 1), integer(period, "period", 1)
        self.axes = integer(axes, "axes", 1)
        positive(tol, "tol")
        integer(max_iter, "max_iter", 1)
        choice(hessian, ("limited-memory", "exact"), "hessian")
        self.n_slow = -(-self.n // self.period)
        self.pinned = bool(pinned)
        lead = self.axes if self.pinned else 0
        if self.n_slow * self.axes == lead:
            raise ValueError("a pinned window of one offset has nothing left to choose")
        x = ca.SX.sym("dr", self.n_slow * self.axes - lead)   # row-major (n_slow, axes)
        p = ca.SX.sym("p", 4 * self.axes + lead)               # e0 | d_hat | pinned offset
        e0, dh = ca.reshape(p[:2 * self.axes], self.axes, 2).T, \
            ca.reshape(p[2 * self.axes:4 * self.axes], self.axes, 2).T
        dr = ca.reshape(ca.vertcat(p[4 * self.axes:], x), self.axes, self.n_slow).T
        rows = ca.repmat(dh[0, :], self.n, 1), ca.repmat(dh[1, :], self.n, 1)
        cost, _ = _unroll(tsm, self.period, e0, *rows, dr, explog=True)  # as ours
        opts = {"print_time": False, "show_eval_warnings": False,
                "ipopt": {"print_level": 0, "sb": "yes", "tol": tol, "max_iter": max_iter,
                          "hessian_approximation": hessian}}
        if jit:
            cc = compiler()
            if cc is None:
                raise RuntimeError("jit=True needs a C compiler ($CC, gcc or cc)")
            opts.update(jit=True, compiler="shell",
                        jit_options={"compiler": cc, "flags": ["-O3", "-march=native"]})
        self._solver = ca.nlpsol("window", "ipopt", {"x": x, "p": p, "f": cost}, opts)
        self._lead = lead
        self.build_seconds = time.perf_counter() - t0

    def solve(self, dr0: ArrayLike, e0: ArrayLike, d_hat: ArrayLike,
              fix_first: ArrayLike | None = None) -> IpoptWindowSolution:
        """IPOPT from the warm start ``dr0`` ``(n_slow, axes)``; ``fix_first`` iff ``pinned``.

        Raises
        ------
        ValueError
            On a wrong shape, a non-finite input, or ``fix_first`` given (or missing) against
            the window's ``pinned``.
        NLPFailed
            If IPOPT reports neither ``Solve_Succeeded`` nor ``Solved_To_Acceptable_Level``.
        """
        m = self.axes
        x0 = _finite(dr0, (self.n_slow, m), "dr0").ravel()
        par = [_finite(e0, (2, m), "e0").ravel(), _finite(d_hat, (2, m), "d_hat").ravel()]
        if (fix_first is not None) != self.pinned:
            raise ValueError(f"fix_first must be {'given' if self.pinned else 'None'} for a "
                             f"window built with pinned={self.pinned}")
        if self.pinned:
            par.append(_finite(fix_first, (m,), "fix_first"))
        p = np.concatenate(par)
        t0 = time.perf_counter()
        sol = self._solver(x0=x0[self._lead:], p=p)
        seconds = time.perf_counter() - t0
        stats = self._solver.stats()
        if stats["return_status"] not in _SOLVED:
            raise NLPFailed(f"IPOPT did not solve the window (n={self.n}, "
                            f"pinned={self.pinned}): {stats['return_status']}")
        dr = np.concatenate([p[4 * m:], np.array(sol["x"]).ravel()]).reshape(self.n_slow, m)
        return IpoptWindowSolution(dr, float(sol["f"]), int(stats["iter_count"]), seconds)

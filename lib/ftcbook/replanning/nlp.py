"""The closed loop (5.29) unrolled in CasADi: the true optimum by IPOPT, and a compiled window.

:func:`nlp_optimum` minimises J (5.47) over the held offsets as a nonlinear program (single
shooting, IPOPT). For the online loop (:mod:`ftcbook.replanning.receding_horizon`) a window's J
and its reverse-mode gradient become a CasADi Function (:func:`compiled_oracle`), and that
Function generated to C, compiled once with a quasi-Newton (BFGS) driver appended, solves a
whole window in one call (:class:`CompiledWindow`): from Python a CasADi Function costs tens of
microseconds per call and scipy's ``minimize`` hundreds per solve, the window's J and gradient
about ten microseconds in C (30 samples; ``pipelines/bench_replanning.py`` measures it).
Compilation reuses the cache of :mod:`ftcbook.arm.compiled_dynamics`.
"""

from __future__ import annotations

import ctypes
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import instance, integer, positive
from ftcbook.compiler import build, compiler
from ftcbook.replanning.discrete_tsm import DiscreteTSM
from ftcbook.replanning.problem import ReplanningProblem
from ftcbook.replanning.sweeps import SweepDidNotConverge, SweepResult


class NLPFailed(RuntimeError):
    """IPOPT did not report a solution."""


def nlp_optimum(problem: ReplanningProblem, *, dr0: ArrayLike | None = None,
                max_iter: int = 3000, tol: float = 1e-10,
                speed_limit: float | None = None) -> SweepResult:
    """The offsets minimising J (5.47) exactly, as a nonlinear program solved by IPOPT (CasADi).

    Single shooting: the decision variables are the held offsets; the closed loop (5.29) is
    unrolled symbolically with ``sign(x)|x|^c`` powers, and IPOPT (limited-memory Hessian)
    minimises J. The returned cost is re-evaluated by :meth:`ReplanningProblem.cost`.
    ``speed_limit`` adds the path constraints ``|e2_k| ≤ speed_limit`` (the velocity, for a
    constant set-point), which neither J nor the thesis's loop contains.

    Raises
    ------
    NLPFailed
        If IPOPT does not report ``Solve_Succeeded`` or ``Solved_To_Acceptable_Level``.
    """
    import casadi as ca

    instance(problem, ReplanningProblem, "problem")
    integer(max_iter, "max_iter", 1)
    positive(tol, "tol")
    t0 = time.perf_counter()
    ns, m = problem.n_slow, problem.axes
    dr = ca.SX.sym("dr", ns, m)
    cost, path = _unroll(problem.tsm, problem.period, problem.e0, problem.d1, problem.d2, dr)
    nlp = {"x": ca.vec(dr), "f": cost}
    bounds = {}
    hessian = "limited-memory" if speed_limit is None else "exact"
    if speed_limit is not None:
        v = float(speed_limit)
        if not np.isfinite(v) or v <= 0:
            raise ValueError(f"speed_limit must be positive and finite; got {speed_limit!r}")
        nlp["g"] = ca.vertcat(*path)
        bounds = {"lbg": -v, "ubg": v}
    solver = ca.nlpsol("replan", "ipopt", nlp,
                       {"print_time": False, "show_eval_warnings": False,
                        "ipopt": {"print_level": 0, "sb": "yes", "max_iter": max_iter,
                                  "tol": tol, "hessian_approximation": hessian}})
    x0 = np.zeros((ns, m)) if dr0 is None else problem._check_dr(dr0)
    sol = solver(x0=x0.ravel(order="F"), **bounds)
    status = solver.stats()["return_status"]
    if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
        raise NLPFailed(f"IPOPT did not solve the re-planning NLP: {status}")
    best = np.array(sol["x"]).reshape((ns, m), order="F")
    j = problem.cost(best)
    if speed_limit is not None and np.abs(problem.rollout(best).e2).max() > speed_limit * 1.001:
        raise NLPFailed("IPOPT's solution violates the speed limit")
    if not np.isclose(j, float(sol["f"]), rtol=1e-8):
        raise NLPFailed(f"IPOPT's J {float(sol['f'])} differs from the re-simulated J {j}")
    return SweepResult(best, j, int(solver.stats()["iter_count"]), 0.0, [],
                       time.perf_counter() - t0)


def _unroll(tsm: DiscreteTSM, period: int, e0, d1, d2, dr, explog: bool = False):
    """J and the velocity errors of the closed loop (5.29) as CasADi expressions in ``dr``.

    ``e0`` is ``(2, axes)``, ``d1, d2`` ``(N, axes)`` (numbers or CasADi expressions).
    ``explog`` writes ``|x|^c`` as ``exp(c log|x|)``: the same values (to rounding), but the
    derivative reuses the power (``c |x|^c / x``) where CasADi's ``pow`` rule calls ``pow``
    again, so the generated J and gradient cost about 30 % less (measured on 90 samples).
    """
    import casadi as ca

    def sig(x, c: float):  # signed_power's twin for CasADi expressions (it is numpy-only)
        return ca.sign(x) * (ca.exp(c * ca.log(ca.fabs(x))) if explog else ca.fabs(x) ** c)

    h, n, m = tsm.h, d1.shape[0], dr.shape[1]
    idx = np.minimum(np.arange(n + 1) // period, dr.shape[0] - 1)
    cost, path = 0, []
    for i in range(m):
        e1, e2 = e0[0, i], e0[1, i]
        cost = cost + e1 ** 2
        for k in range(n):
            eps1 = e1 - dr[int(idx[k]), i]
            eps2 = e2 - (dr[int(idx[k + 1]), i] - dr[int(idx[k]), i]) / h
            p1 = sig(eps1, tsm.gamma)
            s = eps2 + tsm.beta * p1
            phi = (tsm.beta * (p1 - sig(eps1 + h * eps2, tsm.gamma))
                   - tsm.alpha1 * sig(s, tsm.a) - tsm.alpha2 * sig(s, tsm.b))
            e1, e2 = e1 + h * e2 + d1[k, i], e2 + phi + d2[k, i]
            cost = cost + e1 ** 2
            path.append(e2)
    return cost, path



def _window_function(tsm: DiscreteTSM, n: int, period: int, axes: int):
    """``window(dr, e0, d_hat) -> (J, ∂J/∂dr)`` of an ``n``-sample window as a CasADi Function.

    Every argument is flat in numpy's row-major order: ``dr`` of ``(n_slow, axes)`` (so the
    first ``axes`` entries are the first offset), ``e0`` and ``d_hat = (d1, d2)`` of ``(2, axes)``,
    the disturbance held over the window.
    """
    import casadi as ca

    integer(n, "n", 1)
    integer(period, "period", 1)
    integer(axes, "axes", 1)
    ns = -(-n // period)
    x, e0, dh = ca.SX.sym("dr", ns * axes), ca.SX.sym("e0", 2 * axes), ca.SX.sym("dh", 2 * axes)
    e0m, dhm = ca.reshape(e0, axes, 2).T, ca.reshape(dh, axes, 2).T
    rows = ca.repmat(dhm[0, :], n, 1), ca.repmat(dhm[1, :], n, 1)
    cost, _ = _unroll(tsm, period, e0m, *rows, ca.reshape(x, axes, ns).T, explog=True)
    return ca.Function("ftc_window", [x, e0, dh], [cost, ca.gradient(cost, x)])


@lru_cache(maxsize=32)
def compiled_oracle(tsm: DiscreteTSM, n: int, period: int, axes: int) -> Callable:
    """J and ∂J/∂Δr of a window with a constant disturbance, evaluated by a CasADi Function.

    Returns ``f(dr, e0, d_hat) -> (J, grad)`` for ``n`` samples, ``d_hat = (d1, d2)`` of shape
    ``(2, axes)`` held over the window. The gradient is CasADi's reverse mode, i.e. the same
    adjoint recursion as (5.35) without the guard, generated rather than interpreted; the tests
    check it against :meth:`ReplanningProblem.cost_and_gradient`. (The interpreted route, kept
    for machines without a C compiler; :class:`CompiledWindow` is the fast one.)
    """
    import casadi as ca

    fn = _window_function(tsm, n, period, axes)
    dm = ca.DM

    def oracle(d: NDArray[np.float64], e: NDArray[np.float64],
               d_hat: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        j, g = fn.call([dm(d.ravel()), dm(e.ravel()), dm(d_hat.ravel())])
        return float(j), g.full().reshape(d.shape)

    return oracle


_DRIVER = r"""
#include <math.h>
#define NX {nx}
static int ftc_eval(const double* x, const double* e0, const double* dh, double* f, double* g) {{
  const casadi_real* arg[{sz_arg}]; casadi_real* res[{sz_res}];
  casadi_int iw[{sz_iw}]; casadi_real w[{sz_w}];
  arg[0] = x; arg[1] = e0; arg[2] = dh; res[0] = f; res[1] = g;
  return ftc_window(arg, res, iw, w, 0);
}}
int ftc_window_eval(const double* x, const double* e0, const double* dh, double* out) {{
  return ftc_eval(x, e0, dh, out, out + 1);
}}
int ftc_window_repeat(const double* x, const double* e0, const double* dh, double* out,
                      long long calls) {{  /* the same evaluation `calls` times, for timing */
  for (long long c = 0; c < calls; ++c) if (ftc_eval(x, e0, dh, out, out + 1)) return 1;
  return 0;
}}
/* BFGS on x[nfix..NX) (x[0..nfix) held), weak-Wolfe line search (c1 1e-4, c2 0.9) by
   expansion and safeguarded quadratic interpolation, inverse Hessian scaled by s'y/y'y at the
   first update (Nocedal & Wright 2006, Alg. 6.1, eq. 6.20). Stops as scipy's L-BFGS-B does:
   max |g| <= gtol, or a relative decrease of f <= ftol. A trial point whose f or g is not
   finite counts as too long a step. info: f, max |g|, iterations, evaluations. Returns 0
   converged, 1 iteration limit, 2 line search failed, 3 f or g not finite at the start,
   4 evaluation failed, 5 bad nfix. */
int ftc_window_solve(double* x, const double* e0, const double* dh, long long nfix,
                     double gtol, long long max_iter, double ftol, double* info) {{
  double f, ft, g[NX], gt[NX], xt[NX], d[NX], s[NX], y[NX], hy[NX], H[NX * NX];
  double gmax = INFINITY, gd, t, lo, hi, flo, dlo, fhi, dt, sy, yy, yhy, rho, rel;
  long long it = 0, evals = 1;
  int i, j, k, scaled = 0, status = 1, ok;
  if (nfix < 0 || nfix > NX) return 5;
  if (ftc_eval(x, e0, dh, &f, g)) return 4;
  for (i = 0; i < NX * NX; ++i) H[i] = (i % (NX + 1)) == 0;
  for (i = nfix, ft = f; i < NX; ++i) ft += g[i];
  if (!isfinite(ft)) {{ status = 3; goto done; }}
  for (;;) {{
    for (gmax = 0, i = nfix; i < NX; ++i) gmax = fmax(gmax, fabs(g[i]));
    if (!(gmax > gtol)) {{ status = 0; break; }}
    if (it >= max_iter) {{ status = 1; break; }}
    for (gd = 0, i = nfix; i < NX; ++i) {{
      for (d[i] = 0, j = nfix; j < NX; ++j) d[i] -= H[i * NX + j] * g[j];
      gd += g[i] * d[i];
    }}
    if (!(gd < 0)) {{  /* not a descent direction: restart from steepest descent */
      for (i = 0; i < NX * NX; ++i) H[i] = (i % (NX + 1)) == 0;
      for (gd = 0, i = nfix; i < NX; ++i) {{ d[i] = -g[i]; gd -= g[i] * g[i]; }}
      scaled = 0;
    }}
    t = scaled ? 1.0 : fmin(1.0, 1.0 / sqrt(-gd));
    lo = 0; hi = INFINITY; flo = f; dlo = gd; fhi = INFINITY; ok = 0;
    for (i = 0; i < nfix; ++i) xt[i] = x[i];
    for (k = 0; k < 40 && !ok; ++k) {{
      for (i = nfix; i < NX; ++i) xt[i] = x[i] + t * d[i];
      if (ftc_eval(xt, e0, dh, &ft, gt)) return 4;
      ++evals;
      for (dt = 0, i = nfix; i < NX; ++i) dt += gt[i] * d[i];
      if (!isfinite(ft + dt) || ft > f + 1e-4 * t * gd || ft >= flo) {{ hi = t; fhi = ft; }}
      else if (dt < 0.9 * gd) {{ lo = t; flo = ft; dlo = dt; }}
      else ok = 1;
      if (ok) break;
      if (isinf(hi)) {{ t *= 4; continue; }}
      t = 0.5 * (lo + hi);
      if (isfinite(fhi)) {{
        double den = fhi - flo - dlo * (hi - lo);
        if (den > 0) t = lo - 0.5 * dlo * (hi - lo) * (hi - lo) / den;
        t = fmin(fmax(t, lo + 0.1 * (hi - lo)), hi - 0.1 * (hi - lo));
      }}
    }}
    if (!ok) {{  /* no Wolfe point: keep the best Armijo point if there is one */
      if (lo == 0) {{ status = 2; break; }}
      t = lo;
      for (i = nfix; i < NX; ++i) xt[i] = x[i] + t * d[i];
      if (ftc_eval(xt, e0, dh, &ft, gt)) return 4;
      ++evals;
    }}
    for (sy = 0, yy = 0, i = nfix; i < NX; ++i) {{
      s[i] = xt[i] - x[i]; y[i] = gt[i] - g[i]; sy += s[i] * y[i]; yy += y[i] * y[i];
    }}
    rel = (f - ft) / fmax(fmax(fabs(f), fabs(ft)), 1.0);
    for (i = nfix; i < NX; ++i) {{ x[i] = xt[i]; g[i] = gt[i]; }}
    f = ft; ++it;
    if (sy > 1e-300 && yy > 0) {{
      if (!scaled) {{
        for (i = nfix; i < NX; ++i) for (j = nfix; j < NX; ++j) H[i * NX + j] = 0;
        for (i = nfix; i < NX; ++i) H[i * NX + i] = sy / yy;
        scaled = 1;
      }}
      rho = 1.0 / sy;
      for (yhy = 0, i = nfix; i < NX; ++i) {{
        for (hy[i] = 0, j = nfix; j < NX; ++j) hy[i] += H[i * NX + j] * y[j];
        yhy += y[i] * hy[i];
      }}
      for (i = nfix; i < NX; ++i) for (j = nfix; j < NX; ++j)
        H[i * NX + j] += (rho * rho * yhy + rho) * s[i] * s[j]
                         - rho * (hy[i] * s[j] + s[i] * hy[j]);
    }}
    if (rel <= ftol) {{ status = 0; break; }}
  }}
done:
  for (gmax = 0, i = nfix; i < NX; ++i) gmax = fmax(gmax, fabs(g[i]));
  info[0] = f; info[1] = gmax; info[2] = (double)it; info[3] = (double)evals;
  return status;
}}
"""
_STATUS = {1: "iteration limit reached", 2: "line search found no decrease",
           3: "J or its gradient is not finite at the start", 4: "the generated J failed",
           5: "bad nfix"}
_VP, _LL, _D = ctypes.c_void_p, ctypes.c_longlong, ctypes.c_double


@dataclass(frozen=True)
class WindowSolution:
    """A window solved by :meth:`CompiledWindow.solve`: offsets, J, the work it took."""

    dr: NDArray[np.float64]
    cost: float
    iterations: int
    evaluations: int
    residual: float
    """Largest |∂J/∂Δr| over the free offsets at ``dr``."""


class CompiledWindow:
    """One window length's J and gradient generated to C, with a BFGS driver, through ctypes.

    A quasi-Newton like :func:`~ftcbook.replanning.sweeps.sweep_quasi_newton`'s, run in C so
    that a window costs one call from Python: dense BFGS where that uses scipy's L-BFGS-B, with
    the same stopping rules (``max |∂J/∂Δr| ≤ gtol``, or a relative decrease of J of at most
    1e-15, relative to ``max(|J|, 1)``). Both answers meet ``gtol``; in a flat window (J ≪ 1)
    they can lie ~1e-4 apart, where L-BFGS-B's decrease rule stops it first, and this one then
    has the lower J (IPOPT agrees with it). Inputs are validated before the C code runs; one
    set of buffers per instance (not thread-safe).

    Raises
    ------
    RuntimeError
        If there is no C compiler or compilation fails.
    """

    def __init__(self, tsm: DiscreteTSM, n: int, period: int, axes: int) -> None:
        import casadi as ca

        instance(tsm, DiscreteTSM, "tsm")
        cc = compiler()
        if cc is None:
            raise RuntimeError("no C compiler found ($CC, gcc or cc)")
        fn = _window_function(tsm, n, period, axes)
        self.n, self.period, self.axes = int(n), int(period), int(axes)
        self.n_slow = -(-self.n // self.period)
        self.shape = (self.n_slow, self.axes)
        nx = self.n_slow * self.axes
        gen = ca.CodeGenerator("ftc_window.c", {"with_header": False})
        gen.add(fn)
        source = gen.dump() + _DRIVER.format(nx=nx, sz_arg=max(fn.sz_arg(), 3),
                                             sz_res=max(fn.sz_res(), 2), sz_iw=fn.sz_iw() + 1,
                                             sz_w=fn.sz_w() + 1)
        self.library = build(source, cc)
        lib = ctypes.CDLL(str(self.library))
        self._eval, self._solve = lib.ftc_window_eval, lib.ftc_window_solve
        self._eval.argtypes, self._eval.restype = [_VP] * 4, ctypes.c_int
        self._repeat = lib.ftc_window_repeat
        self._repeat.argtypes, self._repeat.restype = [_VP] * 4 + [_LL], ctypes.c_int
        self._solve.argtypes = [_VP, _VP, _VP, _LL, _D, _LL, _D, _VP]
        self._solve.restype = ctypes.c_int
        self._in = np.zeros(nx + 4 * self.axes)        # dr | e0 | d_hat, one buffer
        self._x, self._e0, self._dh = (self._in[:nx], self._in[nx:nx + 2 * axes],
                                       self._in[nx + 2 * axes:])
        self._out, self._info = np.zeros(nx + 1), np.zeros(4)
        self._ptr = [a.ctypes.data for a in (self._x, self._e0, self._dh, self._out, self._info)]

    def _load(self, dr: ArrayLike, e0: ArrayLike, d_hat: ArrayLike) -> None:
        """Copy the inputs into the C buffers; ValueError naming a wrong shape or non-finite one."""
        for name, v, buf, shape in (("dr", dr, self._x, self.shape),
                                    ("e0", e0, self._e0, (2, self.axes)),
                                    ("d_hat", d_hat, self._dh, (2, self.axes))):
            a = np.asarray(v, dtype=float)
            if a.shape != shape:
                raise ValueError(f"{name} must have shape {shape}; got {a.shape}")
            buf[:] = a.ravel()
        if not np.isfinite(self._in).all():
            bad = [k for k, b in (("dr", self._x), ("e0", self._e0), ("d_hat", self._dh))
                   if not np.isfinite(b).all()]
            raise ValueError(f"{', '.join(bad)} must be finite")

    def cost_and_gradient(self, dr: ArrayLike, e0: ArrayLike,
                          d_hat: ArrayLike) -> tuple[float, NDArray[np.float64]]:
        """J (5.47) of the window and ∂J/∂Δr ``(n_slow, axes)`` by the generated C."""
        self._load(dr, e0, d_hat)
        if self._eval(*self._ptr[:4]):
            raise RuntimeError("the generated window J failed")
        return float(self._out[0]), self._out[1:].reshape(self.shape).copy()

    def evaluation_seconds(self, dr: ArrayLike, e0: ArrayLike, d_hat: ArrayLike,
                           calls: int = 2000, rounds: int = 5) -> float:
        """Time (s) of one J + ∇J evaluation in C at ``dr``, looped in C (no Python, no
        ctypes per call): the best over ``rounds`` of the mean over ``calls``."""
        calls, rounds = integer(calls, "calls", 1), integer(rounds, "rounds", 1)
        self._load(dr, e0, d_hat)
        best = np.inf
        for _ in range(rounds):
            t0 = time.perf_counter()
            if self._repeat(*self._ptr[:4], calls):
                raise RuntimeError("the generated window J failed")
            best = min(best, (time.perf_counter() - t0) / calls)
        return best

    def solve(self, dr0: ArrayLike, e0: ArrayLike, d_hat: ArrayLike, *,
              fix_first: ArrayLike | None = None, gtol: float = 1e-6,
              max_iter: int = 500) -> WindowSolution:
        """Minimise the window's J from ``dr0``, with Δr_0 held at ``fix_first`` if given.

        Raises
        ------
        SweepDidNotConverge
            If BFGS stops without meeting ``gtol`` (iteration limit, failed line search).
        """
        positive(gtol, "gtol")
        max_iter = integer(max_iter, "max_iter", 1)
        nfix = 0
        if fix_first is not None:
            first = np.asarray(fix_first, dtype=float)
            if first.shape != (self.axes,) or not np.isfinite(first).all():
                raise ValueError(f"fix_first must be a finite vector of {self.axes}; "
                                 f"got {first!r:.60}")
            nfix = self.axes
        self._load(dr0, e0, d_hat)
        if nfix:
            self._x[:nfix] = first
        status = self._solve(self._ptr[0], self._ptr[1], self._ptr[2], nfix, gtol, max_iter,
                             1e-15, self._ptr[4])
        j, grad, its, evals = self._info.tolist()
        if status:
            raise SweepDidNotConverge(f"compiled BFGS stopped without converging "
                                      f"({_STATUS.get(status, status)}); largest |∂J/∂Δr| "
                                      f"{grad:.3g}", int(its), grad, [j])
        return WindowSolution(self._x.reshape(self.shape).copy(), j, int(its), int(evals), grad)


_WARNED: list[bool] = []


@lru_cache(maxsize=64)
def compiled_window(tsm: DiscreteTSM, n: int, period: int, axes: int) -> CompiledWindow | None:
    """The :class:`CompiledWindow` of a window length (built once per process, the shared object
    cached on disk), or ``None`` without a C compiler: then one ``RuntimeWarning`` says that
    :func:`compiled_oracle` and scipy's L-BFGS-B are used (slower; same optimum to the
    tolerance)."""
    if compiler() is None:
        if not _WARNED:
            _WARNED.append(True)
            warnings.warn("no C compiler found ($CC, gcc or cc): the receding horizon's windows "
                          "use the CasADi Function and scipy (slower, same optimum to the "
                          "tolerance)",
                          RuntimeWarning, stacklevel=3)
        return None
    return CompiledWindow(tsm, n, period, axes)

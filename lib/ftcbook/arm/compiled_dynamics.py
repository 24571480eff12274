"""The Newton-Euler recursion (eqs. (3.7)-(3.17)) in CasADi, generated to C and compiled once.

The recursion of :mod:`ftcbook.arm.newton_euler` is written once more, on CasADi ``SX`` scalars
instead of numpy arrays, with the arm's lengths, masses and inertias as constants. CasADi's
expression graph then drops every product with the zeros and ones of the fixed rotations and link
offsets (the numpy version multiplies by them), common subexpressions are merged (``ca.cse``), and
``CodeGenerator`` writes one C file with the torque ``tau(q, qd, qdd)``, ``M(q)``, the Coriolis and
centrifugal term ``V(q, qd)``, gravity ``G(q)`` and the forward dynamics
``qdd = M^{-1}(tau - V - G)`` of eq. (3.26) (an explicit 3 x 3 Cholesky solve: ``M`` is symmetric
positive definite). A loop over states in C is appended to each, so that a batch costs one call.

The batch loops take the sines and cosines of a chunk of states at once (:mod:`.vector_trig`;
four angles per AVX2 call where glibc's vector library is there), then evaluate the states. The
file is compiled once with the system C compiler (``$CC`` or ``gcc``, ``-O3 -march=native``) into
a shared object cached by :func:`ftcbook.compiler.build` (named by a hash of the source and
flags), and called from Python by a small CPython extension compiled into it, or
through :mod:`ctypes` where Python's headers are missing (:mod:`.entry_points`; a
``casadi.external`` Function costs several microseconds per call, the extension ~0.3 us for a
state). Without a C compiler every function falls back to the numpy route, with one warning. The
numpy route stays the reference (Craig 2005, Sec. 6.5; Featherstone 2008, Sec. 5.3).
"""

from __future__ import annotations

import ctypes
import os
import tempfile
import warnings
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.arm import entry_points as ep
from ftcbook.arm import newton_euler as ne
from ftcbook.arm import vector_trig as vt
from ftcbook.arm.parameters import R_FIXED, ArmParameters
from ftcbook.book.checks import as_batch, instance, same_batch
from ftcbook.compiler import CFLAGS, build, compiler

FUNCTIONS = {"tau": ("q", "qd", "qdd"), "tau_nog": ("q", "qd", "qdd"), "mass": ("q",),
             "bias": ("q", "qd"), "grav": ("q",), "fd": ("q", "qd", "tau")}
"""Generated functions and their inputs (each a 3-vector per state); ``tau_nog`` omits gravity."""
_PREFIX = "ftc_arm_"
CAPACITY = 1024
"""Largest batch copied into the library's own buffer; larger ones are passed in place."""
_F64 = np.dtype(np.float64)


def _fixed_rotations() -> NDArray[np.float64]:
    """``R_FIXED`` with its ``cos(pi/2) ~ 6e-17`` entries set to exactly 0 (and ``+-1`` exact), so
    that the expression graph drops them; the change is below 1e-16 relative."""
    return np.where(np.abs(R_FIXED) < 1e-15, 0.0, np.round(R_FIXED, 15))


def _rnea_sx(arm: ArmParameters, trig, qd, qdd, gravity: bool):
    """Outward recursion (3.7)-(3.11), (3.15) and inward recursion (3.12), (3.16), (3.17) on SX.

    ``trig = (cos q, sin q)``, ``qd``, ``qdd`` are 3-vectors of SX (symbols or constants);
    returns ``tau`` (3 x 1 SX).
    Frame ``i`` is turned from frame ``i-1`` by ``R_FIXED[i] R_z(q_i)``; gravity is an upward
    acceleration of the base (world ``y`` up), as in :func:`ftcbook.arm.newton_euler._rnea`.
    """
    import casadi as ca

    fixed, z = _fixed_rotations(), ca.SX(np.array([0.0, 0.0, 1.0]))
    w, wd = ca.SX.zeros(3), ca.SX.zeros(3)
    vd = ca.SX(np.array([0.0, arm.gravity if gravity else 0.0, 0.0]))
    rot, F, N = [], [], []
    for i in range(3):
        c, s = trig[0][i], trig[1][i]
        R = ca.mtimes(ca.SX(fixed[i]), ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0),
                                                   ca.horzcat(0, 0, 1)))
        P, Pc = ca.SX(arm.origins[i]), ca.SX(arm.com[i])
        vd = ca.mtimes(R.T, ca.cross(wd, P) + ca.cross(w, ca.cross(w, P)) + vd)      # (3.9)
        w_in = ca.mtimes(R.T, w)
        wd = ca.mtimes(R.T, wd) + ca.cross(w_in, qd[i] * z) + qdd[i] * z             # (3.8)
        w = w_in + qd[i] * z                                                          # (3.7)
        vdc = ca.cross(wd, Pc) + ca.cross(w, ca.cross(w, Pc)) + vd                    # (3.10)
        inertia = ca.SX(arm.inertia[i])
        F.append(float(arm.masses[i]) * vdc)                                          # (3.11)
        N.append(ca.mtimes(inertia, wd) + ca.cross(w, ca.mtimes(inertia, w)))         # (3.15)
        rot.append(R)
    f, n, tau = ca.SX.zeros(3), ca.SX.zeros(3), [None] * 3
    for i in (2, 1, 0):
        if i < 2:
            f, n = ca.mtimes(rot[i + 1], f), ca.mtimes(rot[i + 1], n)
        n = N[i] + n + ca.cross(ca.SX(arm.com[i]), F[i]) \
            + ca.cross(ca.SX(arm.origins[i + 1]), f)                                  # (3.16)
        f = f + F[i]                                                                  # (3.12)
        tau[i] = n[2]                                                                 # (3.17)
    return ca.vertcat(*tau)


def _cholesky_solve(M, b):
    """``M^{-1} b`` for a symmetric positive definite 3 x 3 ``M`` by its Cholesky factor (SX)."""
    import casadi as ca

    L = [[None] * 3 for _ in range(3)]
    for j in range(3):
        L[j][j] = ca.sqrt(M[j, j] - sum((L[j][k] ** 2 for k in range(j)), ca.SX(0)))
        for i in range(j + 1, 3):
            L[i][j] = (M[i, j] - sum((L[i][k] * L[j][k] for k in range(j)), ca.SX(0))) / L[j][j]
    y = [None] * 3
    for i in range(3):
        y[i] = (b[i] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0))) / L[i][i]
    x = [None] * 3
    for i in (2, 1, 0):
        x[i] = (y[i] - sum((L[k][i] * x[k] for k in range(i + 1, 3)), ca.SX(0))) / L[i][i]
    return ca.vertcat(*x)


def sx_functions(arm: ArmParameters, trig_inputs: bool = False) -> dict:
    """The CasADi ``SX`` Functions of :data:`FUNCTIONS` for ``arm`` (after ``ca.cse``).

    Each maps 3-vectors to a 3-vector, except ``mass``, whose output is ``M(q)`` transposed
    (so that CasADi's column-major storage reads as numpy's row-major ``M``). With
    ``trig_inputs`` the first input ``q`` is replaced by two, ``cos q`` and ``sin q`` (named
    ``name_cs``; the batch loops compute them for many states at once, :mod:`.vector_trig`).
    """
    import casadi as ca

    instance(arm, ArmParameters, "arm")
    q, qd, qdd, tau, c, s = (ca.SX.sym(n, 3) for n in ("q", "qd", "qdd", "tau", "c", "s"))
    trig = (c, s) if trig_inputs else (ca.cos(q), ca.sin(q))
    zero = ca.SX.zeros(3)
    cols = [_rnea_sx(arm, trig, zero, ca.SX(np.eye(3)[j]), False) for j in range(3)]
    M = ca.horzcat(*cols)                         # M[i, j]: torque i for a unit qdd_j
    h = _rnea_sx(arm, trig, qd, zero, True)       # V + G
    out = {"tau": ([qd, qdd], _rnea_sx(arm, trig, qd, qdd, True)),
           "tau_nog": ([qd, qdd], _rnea_sx(arm, trig, qd, qdd, False)),
           "mass": ([], M.T), "bias": ([qd], _rnea_sx(arm, trig, qd, zero, False)),
           "grav": ([], _rnea_sx(arm, trig, zero, zero, True)),
           "fd": ([qd, tau], _cholesky_solve(M, tau - h))}
    first, suffix = ([c, s], "_cs") if trig_inputs else ([q], "")
    return {name: ca.Function(_PREFIX + name + suffix, first + args, [ca.cse(expr)])
            for name, (args, expr) in out.items()}


_ARITH = ("OP_ADD", "OP_SUB", "OP_MUL", "OP_DIV", "OP_NEG", "OP_SQ", "OP_TWICE", "OP_FMA")
_TRIG = ("OP_SIN", "OP_COS", "OP_SQRT")


def operation_counts(arm: ArmParameters) -> dict[str, dict[str, int]]:
    """Per generated function: arithmetic operations (``+ - * /``, negation, squares; an FMA counts
    two), ``sin``/``cos``/``sqrt`` calls, and CasADi's instruction count (inputs and outputs
    included). The arithmetic count over a machine's scalar flop rate is the flop floor."""
    import casadi as ca

    codes = {getattr(ca, o): o for o in _ARITH + _TRIG if hasattr(ca, o)}
    counts = {}
    for name, fn in sx_functions(arm).items():
        ops = [codes.get(fn.instruction_id(k)) for k in range(fn.n_instructions())]
        counts[name] = {"flops": sum((2 if o == "OP_FMA" else 1) for o in ops if o in _ARITH),
                        "sin_cos_sqrt": sum(o in _TRIG for o in ops),
                        "instructions": fn.n_instructions()}
    return counts


def _wrapper(name: str, fn) -> str:
    """C loop over ``n`` states of the generated ``fn`` (the ``name_cs`` version): per chunk of
    :data:`~ftcbook.arm.vector_trig.CHUNK` states the cosines and sines of all their angles
    first, then the states one by one; inputs and outputs are row-major ``(n, 3)`` (``(n, 3, 3)``
    for the mass matrix) arrays. Returns nonzero on failure."""
    n_in, size, chunk = len(FUNCTIONS[name]), fn.nnz_out(0), vt.CHUNK
    params = ", ".join(f"const casadi_real* x{k}" for k in range(n_in))
    rest = "".join(f" arg[{k + 1}] = x{k} + 3 * j;" for k in range(1, n_in))
    return f"""
int {_PREFIX}{name}_loop({params}, casadi_real* y, long long n) {{
  const casadi_real* arg[{max(fn.sz_arg(), n_in + 1)}]; casadi_real* res[{max(fn.sz_res(), 1)}];
  casadi_int iw[{fn.sz_iw() + 1}]; casadi_real w[{fn.sz_w() + 1}];
  casadi_real c[{3 * chunk}], s[{3 * chunk}];
  for (long long k0 = 0; k0 < n; k0 += {chunk}) {{
    long long m = n - k0 < {chunk} ? n - k0 : {chunk};
    {_PREFIX}sincos(x0 + 3 * k0, c, s, 3 * m);
    for (long long k = 0; k < m; ++k) {{
      long long j = k0 + k;
      arg[0] = c + 3 * k; arg[1] = s + 3 * k;{rest} res[0] = y + {size} * j;
      if ({_PREFIX}{name}_cs(arg, res, iw, w, 0)) return 1;
    }}
  }}
  return 0;
}}
"""


def c_source(arm: ArmParameters, python: bool = False) -> str:
    """The generated C of :func:`sx_functions` with one batch loop per function appended, the
    buffered entry points of :func:`ftcbook.arm.entry_points.buffered_c` and, if ``python``, the
    CPython extension of :func:`ftcbook.arm.entry_points.extension_c`."""
    import casadi as ca

    fns, loops = sx_functions(arm), sx_functions(arm, trig_inputs=True)
    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator("arm_dynamics.c", {"with_header": False})
        for fn in (*fns.values(), *loops.values()):
            gen.add(fn)
        path = Path(gen.generate(tmp + os.sep))
        source = path.read_text()
    source += vt.c_source(_PREFIX) + "".join(_wrapper(name, fn) for name, fn in loops.items()) \
        + ep.buffers_c(_PREFIX, CAPACITY) \
        + "".join(ep.buffered_c(_PREFIX, name, len(FUNCTIONS[name]), CAPACITY) for name in fns)
    if python:
        source = ep.PYTHON_HEADER + source + ep.extension_c(
            _PREFIX, {k: len(v) for k, v in FUNCTIONS.items()}, ("mass",))
    return source


class CompiledDynamics:
    """The compiled functions of one arm, called from Python by one of two routes.

    Methods mirror :mod:`ftcbook.arm.newton_euler`: states ``(3,)`` or ``(B, 3)``, validated
    (shape, finiteness) before anything is evaluated. ``route`` (:mod:`ftcbook.arm.entry_points`):
    ``'extension'`` compiles a CPython extension into the library (Python's headers needed) whose
    functions take float64 C-contiguous arrays with no copy and no ctypes; ``'ctypes'`` copies up
    to :data:`CAPACITY` states into the library's own buffer (shared by the objects of one arm:
    not thread-safe); ``'auto'`` is the first that this machine can build. Other inputs (lists,
    strided views, other dtypes) are converted and validated by :meth:`_call` on either route.

    Raises
    ------
    RuntimeError
        If there is no C compiler, compilation fails, or ``route='extension'`` without headers.
    ValueError
        If ``route`` is not one of the three.
    """

    def __init__(self, arm: ArmParameters, route: str = "auto") -> None:
        instance(arm, ArmParameters, "arm")
        if route not in ("auto", "extension", "ctypes"):
            raise ValueError(f"route must be 'auto', 'extension' or 'ctypes'; got {route!r}")
        cc = compiler()
        if cc is None:
            raise RuntimeError("no C compiler found ($CC, gcc or cc)")
        includes = ep.include_flags() if route != "ctypes" else None
        if route == "extension" and includes is None:
            raise RuntimeError("route='extension' needs Python.h, which is not installed")
        self.arm, self.route = arm, "ctypes" if includes is None else "extension"
        flags = CFLAGS + ((vt.DEFINE,) if vt.available(cc, CFLAGS) else ())
        self.vector_trig = vt.DEFINE in flags
        self.library = build(c_source(arm, python=includes is not None), cc,
                             flags + (includes or ()))
        self._lib = ctypes.CDLL(str(self.library))
        pylib = ctypes.PyDLL(str(self.library))     # keeps the GIL: for the short buffered calls
        self._loops, self._one, self._buf = {}, {}, {}
        for name, inputs in FUNCTIONS.items():
            for table, lib, suffix, args in (
                    (self._loops, self._lib, "loop",
                     [ctypes.c_void_p] * (len(inputs) + 1) + [ctypes.c_longlong]),
                    (self._one, pylib, "one", []), (self._buf, pylib, "buf", [ctypes.c_longlong])):
                fn = getattr(lib, f"{_PREFIX}{name}_{suffix}")
                fn.argtypes, fn.restype = args, ctypes.c_int
                table[name] = fn
        buffer = getattr(pylib, f"{_PREFIX}buffer")
        buffer.restype = ctypes.c_void_p
        io = np.ctypeslib.as_array((ctypes.c_double * (18 * CAPACITY)).from_address(buffer()))
        self._in, out = io[:9 * CAPACITY].reshape(3, CAPACITY, 3), io[9 * CAPACITY:]
        vectors, matrices = out[:3 * CAPACITY].reshape(CAPACITY, 3), out.reshape(CAPACITY, 3, 3)
        self._outs = {name: matrices if name == "mass" else vectors for name in FUNCTIONS}
        if self.route == "extension":
            ext = ep.load_extension(self.library, [
                lambda *xs, n=name: self._call(n, xs) for name in FUNCTIONS])
            self._fast = {name: getattr(ext, name) for name in FUNCTIONS}
        else:
            self._fast = {name: ep.ctypes_entry(self, name, len(inputs), CAPACITY)
                          for name, inputs in FUNCTIONS.items()}

    def external(self, name: str):
        """The compiled function ``name`` (of :data:`FUNCTIONS`) as a ``casadi.external``."""
        import casadi as ca

        return ca.external(_PREFIX + name, str(self.library))

    def _call(self, name: str, xs: tuple) -> NDArray[np.float64]:
        """``name`` on inputs the entry points do not take, validated by
        :func:`ftcbook.book.checks.as_batch` unless finite C-contiguous float64 ``(B, 3)``."""
        single, ins, names = False, xs, FUNCTIONS[name]
        if not all(type(a) is np.ndarray and a.dtype is _F64 and a.ndim == 2 and a.shape[1] == 3
                   and a.flags.c_contiguous and len(a) == len(xs[0])
                   and np.isfinite(a).all() for a in xs):
            batches = [as_batch(a, 3, n) for a, n in zip(xs, names, strict=True)]
            same_batch(*(b for b, _ in batches), names=names)
            single, ins = batches[0][1], [np.ascontiguousarray(b) for b, _ in batches]
        out = np.empty((len(ins[0]), *self._outs[name].shape[1:]))
        status = self._loops[name](*(a.ctypes.data for a in ins), out.ctypes.data, len(out))
        self._check(name, status)
        return out[0] if single else out

    @staticmethod
    def _check(name: str, status: int) -> None:
        if status != 0:
            raise RuntimeError(f"the compiled {name} returned status {status}")

    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike,
                         gravity: bool = True) -> NDArray[np.float64]:
        """``tau = M qdd + V + G`` (3.17); as :func:`ftcbook.arm.newton_euler.inverse_dynamics`."""
        return self._fast["tau" if gravity else "tau_nog"](q, qd, qdd)

    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]:
        """``M(q)`` (3.26), ``(3, 3)`` or ``(B, 3, 3)``."""
        return self._fast["mass"](q)

    def bias_terms(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
        """Coriolis and centrifugal torques ``V(q, qd)`` (3.26)."""
        return self._fast["bias"](q, qd)

    def gravity_torques(self, q: ArrayLike) -> NDArray[np.float64]:
        """Gravity torques ``G(q)`` (3.26)."""
        return self._fast["grav"](q)

    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> NDArray[np.float64]:
        """``qdd = M^{-1}(tau - V - G)`` (3.26), by a Cholesky solve in the generated code."""
        return self._fast["fd"](q, qd, tau)


_COMPILED: dict[tuple, CompiledDynamics | None] = {}
_WARNED: list[bool] = []


def _key(arm: ArmParameters) -> tuple:
    return (arm.gravity, arm.lengths.tobytes(), arm.masses.tobytes(), arm.com.tobytes(),
            arm.inertia.tobytes())


def compiled(arm: ArmParameters) -> CompiledDynamics | None:
    """The compiled dynamics of ``arm`` (built once per distinct arm), or ``None`` without a C
    compiler, in which case one ``RuntimeWarning`` per process says the numpy route is used."""
    instance(arm, ArmParameters, "arm")
    key = _key(arm)
    if key not in _COMPILED:
        if compiler() is None:
            if not _WARNED:
                _WARNED.append(True)
                warnings.warn("no C compiler found ($CC, gcc or cc): the arm's dynamics use the "
                              "numpy Newton-Euler route (slower, same values)", RuntimeWarning,
                              stacklevel=4)
            return None
        _COMPILED[key] = CompiledDynamics(arm)
    return _COMPILED[key]


class NumpyDynamics:
    """The numpy route (:mod:`ftcbook.arm.newton_euler`) behind the methods of
    :class:`CompiledDynamics`, for machines without a C compiler."""

    def __init__(self, arm: ArmParameters) -> None:
        self.arm = instance(arm, ArmParameters, "arm")

    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike,
                         gravity: bool = True) -> NDArray[np.float64]:
        """:func:`ftcbook.arm.newton_euler.inverse_dynamics`."""
        return ne.inverse_dynamics(self.arm, q, qd, qdd, gravity)

    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]:
        """:func:`ftcbook.arm.newton_euler.mass_matrix`."""
        return ne.mass_matrix(self.arm, q)

    def bias_terms(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
        """:func:`ftcbook.arm.newton_euler.bias_terms`."""
        return ne.bias_terms(self.arm, q, qd)

    def gravity_torques(self, q: ArrayLike) -> NDArray[np.float64]:
        """:func:`ftcbook.arm.newton_euler.gravity_torques`."""
        return ne.gravity_torques(self.arm, q)

    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> NDArray[np.float64]:
        """:func:`ftcbook.arm.newton_euler.forward_dynamics`."""
        return ne.forward_dynamics(self.arm, q, qd, tau)


def dynamics(arm: ArmParameters) -> CompiledDynamics | NumpyDynamics:
    """:func:`compiled` ``(arm)``, or the numpy route if there is no C compiler."""
    c = compiled(arm)
    return NumpyDynamics(arm) if c is None else c


def inverse_dynamics(arm: ArmParameters, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike,
                     gravity: bool = True) -> NDArray[np.float64]:
    """Compiled :func:`ftcbook.arm.newton_euler.inverse_dynamics` (numpy without a compiler)."""
    return dynamics(arm).inverse_dynamics(q, qd, qdd, gravity)


def mass_matrix(arm: ArmParameters, q: ArrayLike) -> NDArray[np.float64]:
    """Compiled :func:`ftcbook.arm.newton_euler.mass_matrix` (numpy without a compiler)."""
    return dynamics(arm).mass_matrix(q)


def bias_terms(arm: ArmParameters, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
    """Compiled :func:`ftcbook.arm.newton_euler.bias_terms` (numpy without a compiler)."""
    return dynamics(arm).bias_terms(q, qd)


def gravity_torques(arm: ArmParameters, q: ArrayLike) -> NDArray[np.float64]:
    """Compiled :func:`ftcbook.arm.newton_euler.gravity_torques` (numpy without a compiler)."""
    return dynamics(arm).gravity_torques(q)


def forward_dynamics(arm: ArmParameters, q: ArrayLike, qd: ArrayLike,
                     tau: ArrayLike) -> NDArray[np.float64]:
    """Compiled :func:`ftcbook.arm.newton_euler.forward_dynamics` (numpy without a compiler)."""
    return dynamics(arm).forward_dynamics(q, qd, tau)

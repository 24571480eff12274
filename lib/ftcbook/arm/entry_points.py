"""How Python calls the compiled dynamics of :mod:`ftcbook.arm.compiled_dynamics`: two routes.

A single state costs ~0.07 us of arithmetic, less than any call from Python, so the route decides
the cost of a small batch:

* **CPython extension** (the default when Python's and numpy's headers are found): a few
  ``METH_FASTCALL`` functions, written here in C and compiled into the same shared object as the
  generated code, take the arrays themselves. When every input is an aligned, native-order
  float64 array, of shape ``(3,)`` (any stride: gathered) or C-contiguous ``(B, 3)`` (one
  ``B >= 1`` for all), with finite entries, the batch loop runs on their data into a new array;
  anything else goes to a Python fallback set once (it converts, validates and raises the
  ``ValueError`` naming the argument).
  No library offers this for generated code (``casadi.external`` costs several microseconds a call,
  ctypes ~0.2 us per pointer converted), hence the hand-written glue.
* **ctypes buffers** (without the headers): inputs of up to ``capacity`` states are copied into a
  static buffer of the library and evaluated by entry points that take no pointer.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import sysconfig
from collections.abc import Callable, Mapping
from pathlib import Path
from types import ModuleType

import numpy as np

MODULE = "ftc_arm_entry"
"""Name of the extension module (its ``PyInit_`` symbol); one per compiled arm, by file."""
_ONE = (3,)


def include_flags() -> tuple[str, ...] | None:
    """``-I`` flags for Python's and numpy's headers, or ``None`` if ``Python.h`` is missing."""
    py = Path(sysconfig.get_paths()["include"])
    if not (py / "Python.h").exists():
        return None
    return (f"-I{py}", f"-I{np.get_include()}")


def _python_function(prefix: str, name: str, index: int, n_in: int, matrix: bool) -> str:
    """C of the fast-call function ``name``: checks, evaluates ``{prefix}{name}_loop`` or falls
    back to ``fallback[index]``."""
    xs = range(n_in)
    arrays = " ".join(f"PyArrayObject* a{k} = (PyArrayObject*)args[{k}]; double t{k}[3];"
                      for k in xs)
    points = " ".join(f"const double* p{k} = ftc_data(a{k}, t{k});" for k in xs)
    usable = " && ".join(f"ftc_usable(args[{k}])" for k in xs)
    same = " && ".join(f"ftc_same(a0, a{k})" for k in xs if k) or "1"
    finite = " && ".join(f"!ftc_nonfinite(p{k}, 3 * n)" for k in xs)
    data = ", ".join(f"p{k}" for k in xs)
    tail = "3, 3" if matrix else "3"
    return f"""
static PyObject* ftc_py_{name}(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {{
  if (nargs == {n_in} && {usable}) {{
    {arrays}
    if ({same}) {{
      int nd = PyArray_NDIM(a0);
      long long n = nd == 1 ? 1 : (long long)PyArray_DIM(a0, 0);
      {points}
      if ({finite}) {{
        npy_intp dims[3] = {{(npy_intp)n, 3, 3}};
        npy_intp one[2] = {{{tail}}};
        PyObject* out = nd == 1 ? PyArray_SimpleNew({2 if matrix else 1}, one, NPY_DOUBLE)
                                : PyArray_SimpleNew({3 if matrix else 2}, dims, NPY_DOUBLE);
        if (out == NULL) return NULL;
        if ({prefix}{name}_loop({data}, (double*)PyArray_DATA((PyArrayObject*)out), n) == 0)
          return out;
        Py_DECREF(out);
        PyErr_SetString(PyExc_RuntimeError, "the compiled {name} failed");
        return NULL;
      }}
    }}
  }}
  return PyObject_Vectorcall(ftc_fallback[{index}], args, (size_t)nargs, NULL);
}}
"""


PYTHON_HEADER = "#define PY_SSIZE_T_CLEAN\n#include <Python.h>\n"
"""Put before everything else in a source that ends with :func:`extension_c` (Python's rule)."""


def extension_c(prefix: str, functions: Mapping[str, int], matrices: tuple[str, ...]) -> str:
    """C of the extension module: one fast-call function per entry of ``functions`` (name ->
    number of inputs) calling ``{prefix}{name}_loop`` (outputs ``(3, 3)`` per state for the
    names in ``matrices``, else ``3``), and ``set_fallbacks(f0, f1, ...)`` (one callable per
    function, in order), which must be called before any other. The source must start with
    :data:`PYTHON_HEADER`."""
    names = list(functions)
    head = f"""
#define NPY_NO_DEPRECATED_API NPY_1_20_API_VERSION
#include <numpy/arrayobject.h>
#include <string.h>

static PyObject* ftc_fallback[{len(names)}];

static int ftc_usable(PyObject* o) {{
  if (!PyArray_CheckExact(o)) return 0;
  PyArrayObject* a = (PyArrayObject*)o;
  int nd = PyArray_NDIM(a);
  return PyArray_TYPE(a) == NPY_DOUBLE && PyArray_ISALIGNED(a) && PyArray_ISNOTSWAPPED(a)
         && ((nd == 1 && PyArray_DIM(a, 0) == 3)
             || (nd == 2 && PyArray_DIM(a, 1) == 3 && PyArray_DIM(a, 0) >= 1
                 && PyArray_IS_C_CONTIGUOUS(a)));
}}

/* The data of a usable array; a strided single state is gathered into t first. */
static const double* ftc_data(PyArrayObject* a, double* t) {{
  if (PyArray_IS_C_CONTIGUOUS(a)) return (const double*)PyArray_DATA(a);
  const char* p = (const char*)PyArray_DATA(a);
  npy_intp step = PyArray_STRIDE(a, 0);
  for (int i = 0; i < 3; ++i) memcpy(t + i, p + i * step, sizeof(double));
  return t;
}}

static int ftc_same(PyArrayObject* a, PyArrayObject* b) {{
  return PyArray_NDIM(a) == PyArray_NDIM(b) && PyArray_DIM(a, 0) == PyArray_DIM(b, 0);
}}

static int ftc_nonfinite(const double* x, long long m) {{
  unsigned long long bad = 0, u;
  for (long long i = 0; i < m; ++i) {{
    memcpy(&u, x + i, sizeof u); bad |= (~u & 0x7ff0000000000000ULL) == 0;
  }}
  return bad != 0;
}}
"""
    body = "".join(_python_function(prefix, name, i, functions[name], name in matrices)
                   for i, name in enumerate(names))
    table = "".join(f'  {{"{name}", (PyCFunction)(void (*)(void))ftc_py_{name}, METH_FASTCALL, '
                    f'NULL}},\n' for name in names)
    return head + body + f"""
static PyObject* ftc_set_fallbacks(PyObject* self, PyObject* args) {{
  if (PyTuple_GET_SIZE(args) != {len(names)}) {{
    PyErr_SetString(PyExc_TypeError, "set_fallbacks takes {len(names)} callables");
    return NULL;
  }}
  for (int i = 0; i < {len(names)}; ++i) {{
    PyObject* f = PyTuple_GET_ITEM(args, i);
    if (!PyCallable_Check(f)) {{
      PyErr_SetString(PyExc_TypeError, "set_fallbacks takes callables");
      return NULL;
    }}
    Py_INCREF(f);
    Py_XSETREF(ftc_fallback[i], f);
  }}
  Py_RETURN_NONE;
}}

static PyMethodDef ftc_methods[] = {{
{table}  {{"set_fallbacks", ftc_set_fallbacks, METH_VARARGS, NULL}},
  {{NULL, NULL, 0, NULL}}
}};

static struct PyModuleDef ftc_module = {{PyModuleDef_HEAD_INIT, "{MODULE}", NULL, -1, ftc_methods}};

PyMODINIT_FUNC PyInit_{MODULE}(void) {{
  import_array();
  return PyModule_Create(&ftc_module);
}}
"""


def load_extension(path: Path, fallbacks: list[Callable]) -> ModuleType:
    """The extension module compiled at ``path``, its fallbacks set (one per function, in the
    order of :func:`extension_c`'s ``functions``)."""
    loader = importlib.machinery.ExtensionFileLoader(MODULE, str(path))
    spec = importlib.util.spec_from_file_location(MODULE, str(path), loader=loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    module.set_fallbacks(*fallbacks)
    return module


def buffers_c(prefix: str, capacity: int) -> str:
    """The library's own buffer (three ``(capacity, 3)`` inputs, then the output) and a test for
    non-finite entries (all exponent bits set) that the compiler can vectorise (no early exit)."""
    return (f"\n#include <string.h>\nstatic casadi_real {prefix}io[{18 * capacity}];\n"
            f"void* {prefix}buffer(void) {{ return {prefix}io; }}\n"
            f"static int {prefix}nonfinite(const casadi_real* x, long long m) {{\n"
            f"  unsigned long long bad = 0, u;\n"
            f"  for (long long i = 0; i < m; ++i) {{\n"
            f"    memcpy(&u, x + i, sizeof u); bad |= (~u & 0x7ff0000000000000ULL) == 0;\n  }}\n"
            f"  return bad != 0;\n}}\n")


def buffered_c(prefix: str, name: str, n_in: int, capacity: int) -> str:
    """``name_buf(n)``: the first ``n`` states of the buffers' inputs, each checked finite before
    anything is evaluated (returns ``1 + k`` for the first input ``k`` that is not), evaluated into
    the output buffer; ``name_one()`` is ``n = 1``, without an argument for ctypes to convert."""
    ins = ", ".join(f"{prefix}io + {3 * capacity * k}" for k in range(n_in))
    return (f"\nint {prefix}{name}_buf(long long n) {{\n"
            f"  if (n < 0 || n > {capacity}) return -1;\n"
            f"  for (int k = 0; k < {n_in}; ++k)\n"
            f"    if ({prefix}nonfinite({prefix}io + {3 * capacity} * k, 3 * n)) return 1 + k;\n"
            f"  return {prefix}{name}_loop({ins}, {prefix}io + {9 * capacity}, n) ? -2 : 0;\n}}\n"
            f"int {prefix}{name}_one(void) {{ return {prefix}{name}_buf(1); }}\n")


def ctypes_entry(dyn, name: str, n_in: int, capacity: int) -> Callable:
    """``name`` of ``dyn`` through the buffers: arrays of one shape, ``(3,)`` or ``(B, 3)`` with
    ``B <= capacity``, are copied (converted to float64 as :func:`numpy.asarray` would) into the
    library's buffer and evaluated by ``name_one()`` or ``name_buf(B)``, which check them finite
    first; anything else, or a non-finite input (status ``1 + k``), goes through ``dyn._call``,
    which raises the ``ValueError`` naming it. Written out per number of inputs: a loop over the
    inputs would cost more than the rest of the call."""
    one, buf, out = dyn._one[name], dyn._buf[name], dyn._outs[name]
    b0, b1, b2 = dyn._in
    r0, r1, r2, y = b0[0], b1[0], b2[0], out[0]

    def fits(shape: tuple) -> bool:
        return len(shape) == 2 and shape[1] == 3 and shape[0] <= capacity

    if n_in == 1:
        def fast(a):
            try:
                shape = a.shape
                if shape == _ONE:
                    r0[...] = a
                    if not one():
                        return y.copy()
                elif fits(shape):
                    b0[:shape[0]] = a
                    if not buf(shape[0]):
                        return out[:shape[0]].copy()
            except (AttributeError, TypeError, ValueError):   # not numeric arrays
                pass
            return dyn._call(name, (a,))
    elif n_in == 2:
        def fast(a, b):
            try:
                shape = a.shape
                if shape == _ONE == b.shape:
                    r0[...], r1[...] = a, b
                    if not one():
                        return y.copy()
                elif shape == b.shape and fits(shape):
                    b0[:shape[0]], b1[:shape[0]] = a, b
                    if not buf(shape[0]):
                        return out[:shape[0]].copy()
            except (AttributeError, TypeError, ValueError):
                pass
            return dyn._call(name, (a, b))
    else:
        def fast(a, b, c):
            try:
                shape = a.shape
                if shape == _ONE == b.shape == c.shape:
                    r0[...], r1[...], r2[...] = a, b, c
                    if not one():
                        return y.copy()
                elif shape == b.shape == c.shape and fits(shape):
                    b0[:shape[0]], b1[:shape[0]], b2[:shape[0]] = a, b, c
                    if not buf(shape[0]):
                        return out[:shape[0]].copy()
            except (AttributeError, TypeError, ValueError):
                pass
            return dyn._call(name, (a, b, c))
    return fast

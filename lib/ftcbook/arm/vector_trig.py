"""Sines and cosines of many joint angles at once, for the batch loops of the compiled dynamics.

A state of the arm needs the sine and cosine of its three joint angles: with the C library's
scalar ``sin``/``cos`` that is ~40 ns of the ~70 ns a state costs. glibc's vector math library
(libmvec, linked by ``-lm``) evaluates four angles in one AVX2 call (``_ZGVdN4v_sin``/``_cos``,
at most 4 ulp from the exact value); the loops therefore take every angle of a chunk of states
first, four at a time (the last group padded with zeros, so that a state's values never depend on
its place in the batch: a single state gets the same bits as inside a batch). Where libmvec or
AVX2 is missing the same C falls back to the scalar functions (:func:`available` decides, once).
"""

from __future__ import annotations

import subprocess
import tempfile
from functools import cache
from pathlib import Path

DEFINE = "-DFTC_MVEC"
"""Compiler flag that turns the vector path on (given only where :func:`available` is true)."""
CHUNK = 64
"""States whose angles are taken at once (a chunk's sines and cosines live on the stack)."""

_DECLARE = """
#include <math.h>
#if defined(FTC_MVEC) && defined(__AVX2__)
#include <immintrin.h>
__m256d _ZGVdN4v_sin(__m256d x);
__m256d _ZGVdN4v_cos(__m256d x);
#endif
"""

_PROBE = _DECLARE + """
int main(void) {
#if defined(FTC_MVEC) && defined(__AVX2__)
  double x[4] = {0.0, 0.5, 1.0, 1.5}, y[4];
  _mm256_storeu_pd(y, _ZGVdN4v_sin(_mm256_loadu_pd(x)));
  return !(y[0] == 0.0 && y[3] > 0.99 && y[3] < 1.0);
#else
  return 1;
#endif
}
"""


def c_source(prefix: str) -> str:
    """C of ``{prefix}sincos(q, c, s, m)``: ``c[i] = cos(q[i])``, ``s[i] = sin(q[i])`` for
    ``i < m``, four at a time under :data:`DEFINE` with AVX2, else one at a time."""
    return _DECLARE + f"""
static void {prefix}sincos(const double* q, double* c, double* s, long long m) {{
#if defined(FTC_MVEC) && defined(__AVX2__)
  long long i = 0;
  for (; i + 4 <= m; i += 4) {{
    __m256d x = _mm256_loadu_pd(q + i);
    _mm256_storeu_pd(c + i, _ZGVdN4v_cos(x));
    _mm256_storeu_pd(s + i, _ZGVdN4v_sin(x));
  }}
  if (i < m) {{
    double t[4] = {{0.0, 0.0, 0.0, 0.0}}, tc[4], ts[4];
    for (long long j = 0; i + j < m; ++j) t[j] = q[i + j];
    __m256d x = _mm256_loadu_pd(t);
    _mm256_storeu_pd(tc, _ZGVdN4v_cos(x));
    _mm256_storeu_pd(ts, _ZGVdN4v_sin(x));
    for (long long j = 0; i + j < m; ++j) {{ c[i + j] = tc[j]; s[i + j] = ts[j]; }}
  }}
#else
  for (long long i = 0; i < m; ++i) {{ c[i] = cos(q[i]); s[i] = sin(q[i]); }}
#endif
}}
"""


@cache
def available(cc: str, flags: tuple[str, ...]) -> bool:
    """Whether ``cc`` with ``flags`` builds and runs a program that calls libmvec's AVX2 sine
    (a compiled probe, run once per compiler and flags)."""
    with tempfile.TemporaryDirectory() as tmp:
        src, exe = Path(tmp) / "probe.c", Path(tmp) / "probe"
        src.write_text(_PROBE)
        build = subprocess.run([cc, *[f for f in flags if f not in ("-shared", "-fPIC")], DEFINE,
                                str(src), "-o", str(exe), "-lm"], capture_output=True, check=False)
        if build.returncode != 0:
            return False
        return subprocess.run([str(exe)], capture_output=True, check=False).returncode == 0

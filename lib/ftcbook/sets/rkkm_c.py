"""The C source of :mod:`ftcbook.sets.compiled_search`: Algorithm 1's search and the merge of
parallel generators, as one string (so that a pipeline's manifest, which hashes the modules it
imports, covers it). Hand-written: no library runs this search in compiled code."""

SOURCE = r"""
/* The search of Algorithm 1 (Rakovic, Kerrigan, Kouramas & Mayne 2005) by support functions, one
 * block A^j G at a time, with the outward rounding bounds of ftcbook.sets.outward.
 *
 * Compiled by ftcbook.sets.compiled_search (flags of ftcbook.compiler: -ffp-contract=off,
 * so every product and sum is rounded as written); the numpy search of
 * ftcbook.sets.invariance._rkkm is the reference it is tested against, and
 * ftc_reduce_parallel (below) is Zonotope.reduce_parallel in C. Arrays are row-major.
 *
 * Block j of F (columns j m ... j m + m - 1, leading dimension ld = (cap + 1) m) is
 * B_j = fl(A B_{j-1}), B_0 = G. For each j it evaluates
 *   alpha_j = max_a sum_c |Hs_a B_j[:, c]|          (A^j W in alpha_j W on the facets Hs x <= 1)
 *   M_j     = max_i sum_{k<j} sum_c |B_k[i, c]|      (max_i h_{F_j}(+-e_i))
 * and stops at the first j >= 1 with alpha_j < 1 and
 *   alpha_j M_j + e_j <= limit (1 - alpha_j)       (mode 0, e_j = 0 without outward)
 *   alpha_j <= limit                                (mode 1).
 * With outward (ob = {mu, rW, c_res}, absD = |D|), alpha_j, M_j and e_j are raised as
 * OutwardBounds.adjust raises them; B_j is fl(A B_{j-1}) itself, so the measured part of its
 * residual is zero and only the product's rounding, gamma_n |A| |B_{j-1}|, is left.
 *
 * Returns 0 with out = {s, alpha, M, e}; 1 if no j <= cap passes; 2 if memory ran out. */
#include <math.h>
#include <stdlib.h>

#define FTC_U 0x1p-53

static double ftc_gamma(double k) { return k * FTC_U / (1 - k * FTC_U); }

/* dst[i, c] = sum_k P[i, k] Y[k, c] (|Y[k, c]| with absY), summed over k in order (as a dot
 * product would be, but a row of dst at a time, so that the inner loop runs along c); P is
 * rows x n, Y is n x m with leading dimension ld, dst rows x m with leading dimension ldd. */
static void ftc_product(long long rows, long long n, long long m, const double* P,
                        const double* Y, long long ld, int absY, double* dst, long long ldd) {
  for (long long i = 0; i < rows; ++i) {
    double* d = dst + i * ldd;
    for (long long c = 0; c < m; ++c) d[c] = 0;
    for (long long k = 0; k < n; ++k) {
      const double a = P[i * n + k];
      const double* y = Y + k * ld;
      if (absY)
        for (long long c = 0; c < m; ++c) d[c] += a * fabs(y[c]);
      else
        for (long long c = 0; c < m; ++c) d[c] += a * y[c];
    }
  }
}

/* sum_c max_i X[i, c] and max_i sum_c X[i, c] of an n x m matrix. */
static double ftc_sum_of_max(long long n, long long m, const double* X) {
  double t = 0;
  for (long long c = 0; c < m; ++c) {
    double top = X[c];
    for (long long i = 1; i < n; ++i) top = fmax(top, X[i * m + c]);
    t += top;
  }
  return t;
}

static double ftc_max_of_sum(long long n, long long m, const double* X) {
  double top = 0;
  for (long long i = 0; i < n; ++i) {
    double t = 0;
    for (long long c = 0; c < m; ++c) t += X[i * m + c];
    top = fmax(top, t);
  }
  return top;
}

int ftc_rkkm_search(long long n, long long m, long long p, const double* A, const double* G,
                    const double* Hs, double limit, int mode, long long cap,
                    const double* ob, const double* absD, double* F, double* out) {
  const long long ld = (cap + 1) * m;
  double* work = malloc(sizeof(double) * (size_t)(n + n * n + 3 * n * m + p * m));
  if (work == NULL) return 2;
  double *acc = work, *absA = acc + n, *P1 = absA + n * n, *R = P1 + n * m, *DR = R + n * m;
  double* HB = DR + n * m;
  for (long long i = 0; i < n; ++i) {
    acc[i] = 0;
    for (long long c = 0; c < m; ++c) F[i * ld + c] = G[i * m + c];
    for (long long k = 0; k < n; ++k) absA[i * n + k] = fabs(A[i * n + k]);
  }
  const double gn = ftc_gamma((double)n);
  double cum0 = 0, cum1 = 0, cum2 = 0, a1 = INFINITY;
  int status = 1;
  for (long long j = 0; j <= cap; ++j) {
    double* B = F + j * m;
    if (j > 0) ftc_product(n, n, m, A, B - m, ld, 0, B, ld);
    double alpha = 0, M = 0, e = 0;
    ftc_product(p, n, m, Hs, B, ld, 0, HB, m);
    for (long long a = 0; a < p; ++a) {
      double t = 0;
      for (long long c = 0; c < m; ++c) t += fabs(HB[a * m + c]);
      alpha = fmax(alpha, t);
    }
    for (long long i = 0; i < n; ++i) {
      M = fmax(M, acc[i]);
      double t = 0;
      for (long long c = 0; c < m; ++c) t += fabs(B[i * ld + c]);
      acc[i] += t;
    }
    if (ob != NULL) {
      const double mu = ob[0], rW = ob[1], c_res = ob[2];
      double rho = 0;
      if (j > 0) {
        ftc_product(n, n, m, absA, B - m, ld, 1, R, m);
        for (long long k = 0; k < n * m; ++k) R[k] *= gn;
        ftc_product(n, n, m, absD, R, m, 0, DR, m);
        rho = ftc_sum_of_max(n, m, DR) * (1 + ftc_gamma((double)(2 * n + m + 2)));
      }
      ftc_product(n, n, m, absD, B, ld, 1, P1, m);
      double a_up = (alpha + gn * ftc_max_of_sum(n, m, P1) * (1 + ftc_gamma((double)(n + m))))
                    * (1 + ftc_gamma((double)(m + 1)));
      double cols = ftc_sum_of_max(n, m, P1) * (1 + ftc_gamma((double)(n + m)));
      cum0 += a_up;
      cum1 += rho;
      cum2 += cols;
      if (j == 1) a1 = a_up;
      double den = 1 - mu * (double)(j + 1) * cum1;
      double eps_P = den > 0.5 ? (mu * cum0 * cum1 / den + (double)(3 * n + 3) * FTC_U * cum2)
                                     * (1 + 8 * FTC_U)
                               : INFINITY;
      double raised = (mu * (a_up + eps_P) + mu * eps_P * (1 + mu * (a1 + eps_P)) + mu * c_res)
                      * (1 + 8 * FTC_U);
      double shift = eps_P * mu * rW;
      if (c_res != 0) {
        double tail = 1 - mu * a_up;
        shift = shift + (tail > 0 ? mu * rW * mu * cum0 * c_res / tail : INFINITY);
      }
      M = M * (1 + ftc_gamma((double)((j + 1) * m + n))) + eps_P * mu * rW;
      e = shift * (1 + 4 * FTC_U);
      alpha = raised;
    }
    int ok = mode == 0 ? alpha * M + e <= limit * (1 - alpha) : alpha <= limit;
    if (j >= 1 && alpha < 1 && ok) {
      out[0] = (double)j;
      out[1] = alpha;
      out[2] = M;
      out[3] = e;
      status = 0;
      break;
    }
  }
  free(work);
  return status;
}

/* Zonotope.reduce_parallel of the n x k generators G (row-major), in the same steps and roundings
 * (ftcbook.sets.directions): norms (summed in row order), generators of norm <= tol * max
 * dropped, unit columns signed by their first entry of modulus > 1e-6, keys rint(u f) / f
 * (numpy's round to the decimals of f), a stable sort of the keys in lexicographic order, equal
 * keys merged into the first member's direction times the members' total length (summed in
 * index order). Writes the merged generators to out (n x k, leading dimension k) and returns
 * their number, or -1 if memory ran out. */
static int ftc_key_less(const double* key, long long n, long long a, long long b) {
  const double *x = key + a * n, *y = key + b * n;
  for (long long i = 0; i < n; ++i) {
    if (x[i] < y[i]) return 1;
    if (y[i] < x[i]) return 0;
  }
  return 0;
}

static void ftc_merge_sort(long long* idx, long long* tmp, long long len, const double* key,
                           long long n) {
  if (len < 2) return;
  long long h = len / 2;
  ftc_merge_sort(idx, tmp, h, key, n);
  ftc_merge_sort(idx + h, tmp, len - h, key, n);
  long long i = 0, j = h, t = 0;
  while (i < h && j < len) tmp[t++] = ftc_key_less(key, n, idx[j], idx[i]) ? idx[j++] : idx[i++];
  while (i < h) tmp[t++] = idx[i++];
  while (j < len) tmp[t++] = idx[j++];
  for (long long q = 0; q < len; ++q) idx[q] = tmp[q];
}

long long ftc_reduce_parallel(long long n, long long k, const double* G, double tol, double f,
                              double* out) {
  double* work = malloc(sizeof(double) * (size_t)(k + 2 * n * k + 1));
  long long* idx = malloc(sizeof(long long) * (size_t)(2 * k + 1));
  if (work == NULL || idx == NULL) {
    free(work);
    free(idx);
    return -1;
  }
  double *norms = work, *U = norms + k, *key = U + n * k;  /* U, key: k rows of n */
  double top = 0;
  for (long long c = 0; c < k; ++c) {
    double t = 0;
    for (long long i = 0; i < n; ++i) t += G[i * k + c] * G[i * k + c];
    norms[c] = sqrt(t);
    top = fmax(top, norms[c]);
  }
  long long kept = 0;
  for (long long c = 0; c < k; ++c) {
    if (!(top > 0 && norms[c] > tol * top)) continue;
    long long lead = 0;
    for (long long i = 0; i < n; ++i)
      if (fabs(G[i * k + c] / norms[c]) > 1e-6) { lead = i; break; }
    double u0 = G[lead * k + c] / norms[c];
    double sign = u0 > 0 ? 1.0 : (u0 < 0 ? -1.0 : 0.0);
    for (long long i = 0; i < n; ++i) {
      double u = G[i * k + c] / norms[c] * sign;
      U[kept * n + i] = u;
      key[kept * n + i] = rint(u * f) / f;
    }
    norms[kept] = norms[c];
    idx[kept] = kept;
    ++kept;
  }
  ftc_merge_sort(idx, idx + k, kept, key, n);
  long long groups = 0;
  for (long long q = 0; q < kept;) {
    long long rep = idx[q], r = q + 1;
    double length = 0 + norms[rep];
    while (r < kept && !ftc_key_less(key, n, idx[q], idx[r])) length += norms[idx[r++]];
    for (long long i = 0; i < n; ++i) out[i * k + groups] = U[rep * n + i] * length;
    ++groups;
    q = r;
  }
  free(work);
  free(idx);
  return groups;
}
"""
"""Compiled once per machine by :func:`ftcbook.sets.compiled_search.kernel`."""

"""Guarantees that survive rounding (issue 19): the book's floating-point certificates re-checked
in exact rational arithmetic (FLINT's ``fmpq``) or Arb ball arithmetic, each returning a
:class:`~ftcbook.rigor.verdict.Verdict` (proved / refuted / undecided, with the margin proved).

The float data are exact rationals (every binary float is one, :mod:`~ftcbook.rigor.rationals`),
so each verdict is a statement about the very numbers the book computed:

* :mod:`~ftcbook.rigor.invariance` -- ``A Omega (+) B W subset Omega`` for zonotopes (exact facet
  normals and support functions, :mod:`~ftcbook.rigor.zonotopes`) and the certified ``eps`` of
  the mRPI approximation (Rakovic et al. 2005, Algorithm 1);
* :mod:`~ftcbook.rigor.separation` -- two zonotopes disjoint by a separating hyperplane;
* :mod:`~ftcbook.rigor.polytope` -- points and segments outside ``{H x <= h}`` by Farkas
  certificates (LP duals re-checked, or constructed exactly);
* :mod:`~ftcbook.rigor.definite` -- ``P > 0`` / ``M < 0`` (with a margin) by an exact LDL^T;
* :mod:`~ftcbook.rigor.stability` -- Schur (spectral radius < 1) and Hurwitz stability by exact
  Schur-Cohn and Routh tests on the exact characteristic polynomial, cross-checked by the Arb
  eigenvalue enclosures of :mod:`~ftcbook.rigor.enclosures`.
"""

from ftcbook.rigor.definite import prove_negative_definite, prove_positive_definite
from ftcbook.rigor.enclosures import hurwitz_by_enclosure, schur_by_enclosure
from ftcbook.rigor.invariance import prove_mrpi_eps, prove_rpi
from ftcbook.rigor.polytope import ExactPolytope, prove_point_outside, prove_segment_outside
from ftcbook.rigor.separation import prove_disjoint
from ftcbook.rigor.stability import prove_hurwitz, prove_schur_stable
from ftcbook.rigor.verdict import NotProved, Verdict, all_of

__all__ = ["ExactPolytope", "NotProved", "Verdict", "all_of", "hurwitz_by_enclosure",
           "prove_disjoint", "prove_hurwitz", "prove_mrpi_eps", "prove_negative_definite",
           "prove_point_outside", "prove_positive_definite", "prove_rpi", "prove_schur_stable",
           "prove_segment_outside", "schur_by_enclosure"]

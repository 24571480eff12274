"""Mathematical programs with complementarity constraints (MPCC) on Drake's MathematicalProgram.

One module per idea: :mod:`~ftcbook.mpcc.program` (the problem, :class:`MPCC`),
:mod:`~ftcbook.mpcc.result` (the checked answer and the error), :mod:`~ftcbook.mpcc.stages`
(the NLP solves the methods share: solver, options, acceptance tests), and the methods:
:mod:`~ftcbook.mpcc.scholtes` (Scholtes' relaxation), :mod:`~ftcbook.mpcc.polish` (its
active-set polish), :mod:`~ftcbook.mpcc.penalty` (the exact penalty) and
:mod:`~ftcbook.mpcc.snopt_lcc` (exact complementarity under SNOPT); the certificates:
:mod:`~ftcbook.mpcc.linearise` (first-order data), :mod:`~ftcbook.mpcc.multipliers` (the
multiplier fits and branch LPs), :mod:`~ftcbook.mpcc.stationarity` (S/M/C/W/B, :func:`classify`)
and :mod:`~ftcbook.mpcc.certify` (each method's promise, enforced); and
:mod:`~ftcbook.mpcc.solve` (:func:`solve_mpcc`, the default cascade).
"""

"""Mathematical programs with complementarity constraints (MPCC) on Drake's MathematicalProgram.

One module per idea: :mod:`~ftcbook.mpcc.program` (the problem, :class:`MPCC`),
:mod:`~ftcbook.mpcc.result` (the checked answer and the error), :mod:`~ftcbook.mpcc.stages`
(the NLP solves the methods share: solver, options, acceptance tests), and the methods:
:mod:`~ftcbook.mpcc.scholtes` (Scholtes' relaxation), :mod:`~ftcbook.mpcc.polish` (its
active-set polish), :mod:`~ftcbook.mpcc.penalty` (the exact penalty) and
:mod:`~ftcbook.mpcc.snopt_lcc` (exact complementarity under SNOPT).
"""

"""Set-membership fault detection and isolation of the governor paper (Stoican et al. 2018, Sec. 2
and the example of Sec. 4): chapter 1's library.

One module per idea: :mod:`~ftcbook.fdi.example` (the plant of Sec. 4),
:mod:`~ftcbook.fdi.lifted` (stacked-window matrices ``Theta``, ``Phi`` and the delayed loop),
:mod:`~ftcbook.fdi.delayed_feedback` (designs of ``K``), :mod:`~ftcbook.fdi.gains` (the printed
observer gains matched to sensors), :mod:`~ftcbook.fdi.membership` (exact point-in-set tests),
:mod:`~ftcbook.fdi.design` (the sets of Sec. 2.3 and Corollary 5), :mod:`~ftcbook.fdi.residuals`
(residual (9), decision and switch), :mod:`~ftcbook.fdi.references` (nominal references (2)),
:mod:`~ftcbook.fdi.separation` (condition (17) and the obstacles), :mod:`~ftcbook.fdi.recovery`
(the dwell after a repair), :mod:`~ftcbook.fdi.signals` (bounded noise and fault masks),
:mod:`~ftcbook.fdi.simulation` (the closed loop), :mod:`~ftcbook.fdi.scoring` (what a run shows),
and for the chapter :mod:`~ftcbook.fdi.study` and :mod:`~ftcbook.fdi.figures`.
"""

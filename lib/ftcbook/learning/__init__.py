"""Feedback-error learning with a CMAC feed-forward (chapter 7; Smith 1998, ch. 4).

:mod:`~ftcbook.learning.cmac` (Albus's CMAC), :mod:`~ftcbook.learning.feedback_error_learning`
(plants, references, the FBE loop and the least-squares feed-forward),
:mod:`~ftcbook.learning.batch` (many loops trained at once, value for value as the scalar loop),
:mod:`~ftcbook.learning.study` (the chapter's parameters, cases and measures),
:mod:`~ftcbook.learning.verdicts` (the test behind each claims row),
:mod:`~ftcbook.learning.sensitivity` and :mod:`~ftcbook.learning.sensitivity_report` (the
verdicts under every reading one lost digit away and under the impulse step model),
:mod:`~ftcbook.learning.yardsticks` (what a learned feed-forward is measured against) and
:mod:`~ftcbook.learning.figures` (figs 4.6–4.11 of the thesis and the chapter's other figures).
"""

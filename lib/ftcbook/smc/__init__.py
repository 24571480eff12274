"""Fault-matrix fault-tolerant control of chapter 5 (Yan 2017, ch. 4): the fixed-time terminal
sliding mode, the disturbance and fault-matrix observers, and the Lyapunov conditions as SDPs."""

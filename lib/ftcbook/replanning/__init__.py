"""Set-point re-planning of chapter 6 (Yan 2017, ch. 5): the discrete terminal sliding mode, the
holonomic robot, the Hamiltonian outer loop, its sweeps and the IPOPT optimum."""

"""The reference governor of chapter 2 (Stoican et al. 2018, Sec. 3–4): the slow model and its
mapped points, the FDI obstacles, segment exclusion, the point-wise, dual and MPCC programs, the
certificate, receding runs and the MILP/SCIP baselines."""

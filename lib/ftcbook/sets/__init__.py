"""Sets for chapters 1 and 2: zonotopes and robust positively invariant outer approximations."""

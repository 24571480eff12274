"""Control primitives shared by several chapters: pole placement and observer gains
(chapters 1 and 4), sign-keeping fractional powers (chapters 5 and 6)."""

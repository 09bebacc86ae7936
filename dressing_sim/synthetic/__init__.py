"""The synthetic benchmark of the paper (Section V-A, Table I)."""

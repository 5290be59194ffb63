"""One boundary point and the chain of points along a limit (thesis §3.3.1)."""

"""Sweeps over conditions, one cached task per boundary point (thesis Tables 1-2)."""

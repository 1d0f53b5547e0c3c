"""Closed-loop evaluation: simulated operators, planner, filter and PyBullet arm (Table I)."""

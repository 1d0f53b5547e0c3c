"""sim_robot package."""

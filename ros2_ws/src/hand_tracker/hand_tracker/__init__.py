"""hand_tracker package."""

"""we_filter package."""

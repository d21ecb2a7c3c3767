"""The spatial_model service (its issue fills this package)."""

"""The controller service (its issue fills this package)."""

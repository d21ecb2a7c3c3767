"""The sim service (its issue fills this package)."""

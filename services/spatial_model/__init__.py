"""The spatial_model service: learns regions, exits, doors, trails, conveyors and the skeleton
after each reached target (docs/semaforr.md §5)."""

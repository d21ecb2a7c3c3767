"""The four whynav services: sim, controller, spatial_model and why."""

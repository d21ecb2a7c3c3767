"""Operating the services: starting, supervising, stopping and inspecting a deployment."""

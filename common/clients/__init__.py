"""Clients of the services' keys, for any process that asks them (they live with the contract,
so no service imports another service to talk to it)."""

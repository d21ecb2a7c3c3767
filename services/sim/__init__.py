"""The sim service: the world, the Freight's disc body and its 660-beam laser, driven one
action at a time."""

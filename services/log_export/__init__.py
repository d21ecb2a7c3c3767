"""`whynav log export`: a run's decision log as an MCAP file that Foxglove and other MCAP
tools open (JSON channels with JSON Schema, Foxglove's own messages, the explanations)."""

"""Parts every whynav service shares: wire records, action names, the command line."""

"""Low-level feedback LeafSystems that drive the station's robots (they know nothing of search)."""

"""Drawing: matplotlib figures (read-only views of scenes and graphs) and Meshcat recording."""

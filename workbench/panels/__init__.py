"""GUI panels of the browser workbench; each owns its controls and scene nodes (imports viser)."""

"""One module per family of scenarios; each env documents its 20 standard variations."""

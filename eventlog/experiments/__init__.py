"""The papers' experiments end to end, the demo, and model training."""

"""The zenoh bus layer: sessions, the recorder and the player."""

"""The MCAP file layer: writing, reading, sizing, recovering and describing logs."""

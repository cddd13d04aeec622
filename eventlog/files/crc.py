"""CRC-32 of MCAP records (zlib's, IEEE 802.3), by ISA-L: about 40 GB/s here against zlib's 2.4 GB/s, so a
chunk's check costs 15 us a 600 KB depth frame instead of 0.25 ms, on the writer's and every reader's path."""

from isal.isal_zlib import crc32

__all__ = ["crc32"]

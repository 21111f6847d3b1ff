"""Byte-level fixtures for the reader tests, written with `struct` from the layout
tables of core/FORMATS.md (independent of Cairn's own encoders)."""

import struct


def tipsy_dark(path, time, particles, big_endian=True):
    """A tipsy file of dark-matter records only: each particle (mass, (x, y, z), (vx, vy, vz), eps)."""
    e = ">" if big_endian else "<"
    out = struct.pack(e + "d6i", time, len(particles), 3, 0, len(particles), 0, 0)
    for mass, pos, vel, eps in particles:
        out += struct.pack(e + "9f", mass, *pos, *vel, eps, 0.0)
    with open(path, "wb") as f:
        f.write(out)


def rebound4_archive(path, t, G, particles, unit_hashes=()):
    """A REBOUND 4.0.0 binary (one snapshot, simulationarchive version 3): each particle
    (x, y, z, vx, vy, vz, m, r); unit_hashes: the Python unit-name hashes (fields 130-132)."""
    def field(type_id, data):
        return struct.pack("<IIQ", type_id, 0, len(data)) + data

    header = b"REBOUND Binary File. Version: 4.0.0\0"
    header = header + b"0" * (64 - len(header))
    body = field(0, struct.pack("<d", t)) + field(1, struct.pack("<d", G)) + field(4, struct.pack("<I", len(particles)))
    records = b""
    for x, y, z, vx, vy, vz, m, r in particles:
        records += struct.pack("<6d", x, y, z, vx, vy, vz) + struct.pack("<3d", 0.0, 0.0, 0.0)
        records += struct.pack("<3d", m, r, 0.0) + struct.pack("<QIIQQ", 0, 0, 0, 0, 0)
    body += field(85, records) + field(125, struct.pack("<I", 3))
    for k, h in enumerate(unit_hashes):
        body += field(130 + k, struct.pack("<I", h))
    body += field(9999, b"")
    blob = struct.pack("<3i", 0, 0, 0)
    with open(path, "wb") as f:
        f.write(header + body + blob)

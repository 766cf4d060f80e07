"""Binary CAN logs for itpms-can's readers, written by independent tools, and what those
tools read back from them.

- logs/python_can.blf: python-can's BLFWriter (zlib containers of 600 bytes, so that objects
  are split across containers): classical, extended, remote, CAN FD and error frames;
- logs/objects_v2.blf: written here object by object: header version 2 with nanosecond
  stamps, CAN_MESSAGE2 and CAN_FD_MESSAGE_64 objects, a marker, an uncompressed container;
- logs/python_can.mf4, python_can_plain.mf4, python_can_deflate.mf4: python-can's
  MF4Writer (asammdf), the same frames as the BLF, with its default compression
  (transposed and deflated DZ blocks), none (DT) and deflate (DZ);
- logs/unsorted.mf4, unsorted_dz.mf4: written here block by block, an unsorted data group
  (data and remote frames as two channel groups in one record stream, each record behind
  its record identifier), as a plain DT block and as a deflated DZ block; read back with
  asammdf to check that they are MDF 4.10 as asammdf reads it;
- logs/expected.json: for each file, the frames python-can's own readers give back:
  {"t", "id", "extended", "remote", "fd", "channel", "data": hex}, error frames left out.

    bash scripts/references.sh can/tests/data/make_logs.py
"""
import json
import os
import random
import struct
import zlib

import can
from can.io.blf import BLFReader, BLFWriter

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "logs")
os.makedirs(OUT, exist_ok=True)
random.seed(22)

START = 1_700_000_000.25


def frames():
    out = []
    t = START
    for k in range(300):
        t += random.choice([0.001, 0.0137, 0.02])
        kind = k % 10
        if kind == 7:
            n = random.choice([12, 16, 24, 32, 48, 64])
            out.append(can.Message(timestamp=t, arbitration_id=random.randrange(0x800),
                                   is_extended_id=False, is_fd=True, bitrate_switch=True,
                                   data=bytes(random.randrange(256) for _ in range(n)),
                                   channel=1))
        elif kind == 8:
            out.append(can.Message(timestamp=t, arbitration_id=random.randrange(0x800),
                                   is_remote_frame=True, dlc=random.randrange(9),
                                   is_extended_id=False, channel=0))
        elif kind == 9 and k % 20 == 9:
            out.append(can.Message(timestamp=t, is_error_frame=True, channel=0))
        else:
            ext = kind == 5
            n = random.randrange(9)
            out.append(can.Message(timestamp=t,
                                   arbitration_id=random.randrange(1 << 29 if ext else 1 << 11),
                                   is_extended_id=ext,
                                   data=bytes(random.randrange(256) for _ in range(n)),
                                   channel=0))
    return out


def as_json(m):
    data = b"" if m.is_remote_frame else bytes(m.data)
    return {"t": m.timestamp, "id": m.arbitration_id, "extended": m.is_extended_id,
            "remote": m.is_remote_frame, "fd": m.is_fd, "channel": int(m.channel or 0),
            "data": data.hex()}


def read_back(reader):
    return [as_json(m) for m in reader if not m.is_error_frame]


def write_python_can_blf(path, msgs):
    with BLFWriter(path, max_container_size=600) as w:
        for m in msgs:
            w.on_message_received(m)


# --- a BLF written object by object --------------------------------------------------------

def systemtime(t):
    import datetime
    d = datetime.datetime.fromtimestamp(round(t, 3), tz=datetime.timezone.utc)
    return (d.year, d.month, d.isoweekday() % 7, d.day, d.hour, d.minute, d.second,
            d.microsecond // 1000)


def obj_v2(obj_type, stamp_ns, body):
    header_size = 16 + 24
    size = header_size + len(body)
    base = struct.pack("<4sHHLL", b"LOBJ", header_size, 2, size, obj_type)
    # flags 2 = nanoseconds, timestamp status, object version, timestamp, original stamp
    v2 = struct.pack("<LBxHQQ", 2, 0, 0, stamp_ns, 0)
    return base + v2 + body


def container(payload, compress):
    data = zlib.compress(payload) if compress else payload
    size = 16 + 16 + len(data)
    head = struct.pack("<4sHHLL", b"LOBJ", 16, 1, size, 10)
    return head + struct.pack("<H6xL4x", 2 if compress else 0, len(payload)) + data + \
        b"\x00" * (size % 4)


def write_objects_v2_blf(path, msgs):
    start = round(msgs[0].timestamp - 0.5, 3)
    objects = []
    for i, m in enumerate(msgs):
        ns = round((m.timestamp - start) * 1e9)
        arb = m.arbitration_id | (0x80000000 if m.is_extended_id else 0)
        if m.is_error_frame:
            continue
        if m.is_fd or i % 3 == 0:
            # CAN_FD_MESSAGE_64: channel, dlc, valid bytes, tx count, id, frame length,
            # flags (EDL 0x1000, BRS 0x2000, remote 0x10), two bit rates, two offsets,
            # bit count, direction, extended data offset, crc; then the data.
            flags = (0x1000 if m.is_fd else 0) | (0x2000 if m.bitrate_switch else 0) | \
                (0x10 if m.is_remote_frame else 0)
            data = b"" if m.is_remote_frame else bytes(m.data)
            body = struct.pack("<BBBBLLLLLLLHBBL", int(m.channel) + 1, can.util.len2dlc(len(data)),
                               len(data), 0, arb, 0, flags, 0, 0, 0, 0, 0, 0, 0, 0) + data
            objects.append(obj_v2(101, ns, body))
        else:
            # CAN_MESSAGE2: channel, flags (remote 0x80), dlc, id, data[8], frame length,
            # bit count, reserved.
            flags = 0x80 if m.is_remote_frame else 0
            data = (b"" if m.is_remote_frame else bytes(m.data)).ljust(8, b"\x00")
            dlc = m.dlc if m.is_remote_frame else len(m.data)
            body = struct.pack("<HBBL8sLBBH", int(m.channel) + 1, flags, dlc, arb, data, 0, 0,
                               0, 0)
            objects.append(obj_v2(86, ns, body))
        if i == 40:
            # A global marker (type 96), to be skipped.
            objects.append(obj_v2(96, ns, b"\x00" * 40))
    # Objects padded to 4 bytes inside containers, as Vector's writer does.
    stream = b"".join(o + b"\x00" * (-len(o) % 4) for o in objects)
    chunks = [stream[i:i + 700] for i in range(0, len(stream), 700)]
    body = b"".join(container(c, compress=(k % 2 == 0)) for k, c in enumerate(chunks))
    header = [b"LOGG", 144, 5, 0, 0, 0, 2, 6, 8, 1, 144 + len(body), 144 + len(stream),
              len(objects), 0, *systemtime(start), *systemtime(msgs[-1].timestamp)]
    with open(path, "wb") as f:
        f.write(struct.pack("<4sLBBBBBBBBQQLL8H8H", *header).ljust(144, b"\x00"))
        f.write(body)


# --- an unsorted MDF4 written block by block -----------------------------------------------

def block(kind, links, data):
    """An MDF4 block: ##XX, reserved, length, link count, links, data (padded to 8)."""
    data = data + b"\x00" * (-len(data) % 8)
    return (b"##" + kind + b"\x00" * 4 + struct.pack("<QQ", 24 + 8 * len(links) + len(data), len(links))
            + b"".join(struct.pack("<Q", l) for l in links) + data)


class Mdf:
    """Blocks laid out one after another; links are byte offsets."""

    def __init__(self):
        self.out = bytearray(64)  # the ID block, written at the end

    def add(self, kind, links, data):
        at = len(self.out)
        self.out += block(kind, links, data)
        return at

    def patch_link(self, at, index, value):
        struct.pack_into("<Q", self.out, at + 24 + 8 * index, value)


def write_unsorted_mf4(path, msgs, compress):
    f = Mdf()
    start_ns = int(round(msgs[0].timestamp - 0.5, 3) * 1e9)
    hd = f.add(b"HD", [0] * 6, struct.pack("<QhhBBBxdd", start_ns, 0, 0, 0, 0, 0, 0.0, 0.0))

    def text(s):
        return f.add(b"TX", [], s.encode() + b"\x00")

    def channels(prefix, fields):
        """A CN chain: (name, cn_type, sync, data_type, byte_offset, bit_count)."""
        first = 0
        for name, cn_type, sync, dtype, offset, bits in reversed(fields):
            full = name if cn_type == 2 else f"{prefix}.{name}"
            tx = text(full)
            data = struct.pack("<BBBBIIIIBBHdddddd", cn_type, sync, dtype, 0, offset, bits, 0, 0,
                               0, 0, 0, 0, 0, 0, 0, 0, 0)
            first = f.add(b"CN", [first, 0, tx, 0, 0, 0, 0, 0], data)
        return first

    # Data frames: record id 1; t, BusChannel, ID, IDE, DLC, DataLength, EDL, DataBytes[64].
    data_fields = [("t", 2, 1, 4, 0, 64), ("BusChannel", 0, 0, 0, 8, 8), ("ID", 0, 0, 0, 9, 32),
                   ("IDE", 0, 0, 0, 13, 8), ("DLC", 0, 0, 0, 14, 8), ("DataLength", 0, 0, 0, 15, 8),
                   ("EDL", 0, 0, 0, 16, 8), ("DataBytes", 0, 0, 10, 17, 512)]
    remote_fields = data_fields[:6]
    records, counts = bytearray(), {1: 0, 2: 0}
    expected = []
    for m in msgs:
        if m.is_error_frame:
            continue
        t = m.timestamp - start_ns / 1e9
        ide = int(m.is_extended_id)
        if m.is_remote_frame:
            records += struct.pack("<BdBIBBB", 2, t, int(m.channel) + 1, m.arbitration_id, ide,
                                   m.dlc, m.dlc)
            counts[2] += 1
        else:
            data = bytes(m.data)
            records += struct.pack("<BdBIBBBB", 1, t, int(m.channel) + 1, m.arbitration_id, ide,
                                   can.util.len2dlc(len(data)), len(data), int(m.is_fd)) + data.ljust(64, b"\x00")
            counts[1] += 1
        expected.append({"t": start_ns / 1e9 + t, "id": m.arbitration_id,
                         "extended": m.is_extended_id, "remote": m.is_remote_frame,
                         "fd": m.is_fd, "channel": int(m.channel) + 1,
                         "data": "" if m.is_remote_frame else bytes(m.data).hex()})
    cn_data = channels("CAN_DataFrame", data_fields)
    cn_remote = channels("CAN_RemoteFrame", remote_fields)
    cg_remote = f.add(b"CG", [0, cn_remote, text("CAN_RemoteFrame"), 0, 0, 0],
                      struct.pack("<QQHH4xII", 2, counts[2], 0, 0, 16, 0))
    cg_data = f.add(b"CG", [cg_remote, cn_data, text("CAN_DataFrame"), 0, 0, 0],
                    struct.pack("<QQHH4xII", 1, counts[1], 0, 0, 81, 0))
    raw = bytes(records)
    if compress:
        z = zlib.compress(raw)
        dt = f.add(b"DZ", [], b"DT" + struct.pack("<BxIQQ", 0, 0, len(raw), len(z)) + z)
    else:
        dt = f.add(b"DT", [], raw)
    dg = f.add(b"DG", [0, cg_data, dt, 0], struct.pack("<B7x", 1))
    f.patch_link(hd, 0, dg)
    f.out[0:64] = (b"MDF     " + b"4.10    " + b"itpms   " + b"\x00" * 4 + struct.pack("<H", 410)
                   + b"\x00" * 30 + b"\x00" * 4)
    f.out[64:64] = b""
    with open(path, "wb") as out:
        out.write(f.out)
    # asammdf must read it as the frames written.
    from asammdf import MDF
    mdf = MDF(path)
    ids = list(mdf.get("CAN_DataFrame.ID", group=0).samples) + list(mdf.get("CAN_RemoteFrame.ID", group=1).samples)
    assert sorted(ids) == sorted(e["id"] for e in expected), "asammdf reads the ids back"
    return sorted(expected, key=lambda e: e["t"])


def write_mf4(path, msgs, **kwargs):
    from can.io.mf4 import MF4Writer
    with MF4Writer(path, **kwargs) as w:
        for m in msgs:
            w.on_message_received(m)


def main():
    msgs = frames()
    expected = {}
    blf = os.path.join(OUT, "python_can.blf")
    write_python_can_blf(blf, msgs)
    expected["python_can.blf"] = read_back(BLFReader(blf))
    v2 = os.path.join(OUT, "objects_v2.blf")
    write_objects_v2_blf(v2, msgs)
    expected["objects_v2.blf"] = read_back(BLFReader(v2))
    assert len(expected["objects_v2.blf"]) == len(expected["python_can.blf"])
    from can.io.mf4 import MF4Reader
    for name, level in [("python_can.mf4", 2), ("python_can_plain.mf4", 0),
                        ("python_can_deflate.mf4", 1)]:
        mf4 = os.path.join(OUT, name)
        write_mf4(mf4, msgs, compression_level=level)
        expected[name] = read_back(MF4Reader(mf4))
    for name, compress in [("unsorted.mf4", False), ("unsorted_dz.mf4", True)]:
        expected[name] = write_unsorted_mf4(os.path.join(OUT, name), msgs, compress)
    with open(os.path.join(OUT, "expected.json"), "w") as f:
        json.dump(expected, f, indent=0)
    for name, fr in expected.items():
        print(f"{name}: {len(fr)} frames, {os.path.getsize(os.path.join(OUT, name))} bytes")


main()

"""Test vectors for itpms-can's decoder, made by an independent tool (cantools).

For each message of interest: frames that cantools encoded from random physical values
within each signal's range (every other frame of the real DBCs' messages) and random raw
payloads, decoded by cantools; written to vectors.json as
{"dbc", "message", "id", "extended", "data": hex, "signals": {name: value}}.

    pip install cantools opendbc
    python3 make_vectors.py

ford_lincoln_base_pt.dbc and toyota_2017.dbc (generator/toyota/_toyota_2017.dbc) are copies
from the opendbc package (MIT); synthetic.dbc covers what those two do not (Intel signed,
64-bit, IEEE float, multiplexing, extended identifiers, short messages).
"""
import json
import os
import random

import cantools

HERE = os.path.dirname(os.path.abspath(__file__))
random.seed(8)

CASES = [
    ("ford_lincoln_base_pt.dbc", ["WheelSpeed", "BrakeSysFeatures"]),
    ("toyota_2017.dbc", ["WHEEL_SPEEDS", "SPEED", "STEER_ANGLE_SENSOR"]),
    ("synthetic.dbc", ["IntelMix", "MotorolaMix", "Full64", "Full64Big", "Floats", "Muxed",
                       "ExtendedId", "Short"]),
]

vectors = []
for dbc_name, messages in CASES:
    db = cantools.database.load_file(os.path.join(HERE, dbc_name), strict=False)
    for name in messages:
        m = db.get_message_by_name(name)
        for k in range(40):
            if name == "Floats":
                # Finite floats only: random bits may be NaN.
                data = m.encode({"Single": random.uniform(-1e6, 1e6),
                                 "SingleBig": random.uniform(-1e3, 1e3)})
            elif dbc_name != "synthetic.dbc" and k % 2 == 0:
                # Physical values within each signal's range, encoded by cantools.
                values = {}
                for sig in m.signals:
                    lo = sig.minimum if sig.minimum is not None else 0.0
                    hi = sig.maximum if sig.maximum is not None and sig.maximum > lo else lo + 100.0
                    values[sig.name] = random.uniform(lo, hi)
                data = m.encode(values, strict=False)
            elif name == "Muxed":
                page = k % 2
                raw = bytearray(random.getrandbits(8) for _ in range(m.length))
                raw[0] = (raw[0] & 0xF0) | page
                data = bytes(raw)
            else:
                data = bytes(random.getrandbits(8) for _ in range(m.length))
            decoded = m.decode(data, decode_choices=False, scaling=True)
            vectors.append({
                "dbc": dbc_name,
                "message": name,
                "id": m.frame_id,
                "extended": m.is_extended_frame,
                "data": data.hex(),
                "signals": {s: float(v) for s, v in decoded.items()},
            })

with open(os.path.join(HERE, "vectors.json"), "w") as f:
    json.dump(vectors, f, indent=0)
print(len(vectors), "vectors")

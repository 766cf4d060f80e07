"""Encodes a drive that `itpms simulate` wrote (CSV) into a CAN log through a real DBC and
an itpms signal map, with cantools and python-can, independently of itpms's own encoder:
units, sign signals, qualifier bits, validity flags, sentinels, alive counters and (for VW
MQB) opendbc's own checksum function.

    python encode_drive.py DRIVE.csv DBC_NAME MAP.toml OUT.{blf,asc,log} OUT_DIR

DBC_NAME is a DBC of the opendbc package (`vw_mqb`), or one its generator makes
(`toyota_nodsu_pt_generated`); it is written to OUT_DIR/DBC_NAME.dbc. Writes OUT (BLF through python-can's BLFWriter, ASC through ASCWriter, candump through
CanutilsLogWriter), OUT_DIR/mapped.csv (the drive with only the fields the map carries,
the others blank: the CSV replay to compare with) and OUT_DIR/resolution.json (each mapped
field's DBC resolution in SI units).
"""
import csv
import json
import math
import os
import sys
import tomllib

import can
import cantools

CSV_COLUMN = {
    "wheel_speed_fl": "wheel_speed_fl_radps",
    "wheel_speed_fr": "wheel_speed_fr_radps",
    "wheel_speed_rl": "wheel_speed_rl_radps",
    "wheel_speed_rr": "wheel_speed_rr_radps",
    "steering_wheel_angle": "steering_wheel_angle_rad",
    "yaw_rate": "yaw_rate_radps",
    "accel_lat": "accel_lat_mps2",
    "accel_long": "accel_long_mps2",
    "vehicle_speed": "vehicle_speed_mps",
    "gps_speed": "gps_speed_mps",
    "brake_active": "brake_active",
    "abs_active": "abs_active",
    "esc_active": "esc_active",
    "gear": "gear",
    "door_open": "door_open",
    "ambient_temperature": "ambient_temperature_k",
}

DEG = math.pi / 180.0


def si_per_unit(field, unit, radius):
    """SI units per one DBC unit, and the offset (value_si = dbc * a + b)."""
    u = unit.strip().lower().replace(" ", "")
    aliases = {"unit_kilometerperhour": "km/h", "unit_degreofarc": "deg",
               "unit_degreofarcpersecon": "deg/s", "unit_meterperseconsquar": "m/s^2",
               "unit_forceofgravi": "g", "degrees": "deg", "kph": "km/h"}
    u = aliases.get(u, u)
    if field.startswith("wheel_speed"):
        if u == "rad/s":
            return 1.0, 0.0
        return {"km/h": 1 / 3.6, "m/s": 1.0, "mph": 0.44704}[u] / radius, 0.0
    if field == "steering_wheel_angle":
        return {"deg": DEG, "rad": 1.0}[u], 0.0
    if field == "yaw_rate":
        return {"deg/s": DEG, "rad/s": 1.0}[u], 0.0
    if field.startswith("accel"):
        return {"m/s^2": 1.0, "g": 9.80665}[u], 0.0
    if field in ("vehicle_speed", "gps_speed"):
        return {"km/h": 1 / 3.6, "m/s": 1.0, "mph": 0.44704}[u], 0.0
    if field == "ambient_temperature":
        return {"degc": (1.0, 273.15), "k": (1.0, 0.0)}[u]
    return 1.0, 0.0


def writer_for(path):
    ext = os.path.splitext(path)[1].lower()
    if ext == ".blf":
        return can.io.BLFWriter(path)
    if ext == ".asc":
        return can.io.ASCWriter(path)
    if ext == ".mf4":
        return can.io.MF4Writer(path)
    return can.io.CanutilsLogWriter(path)


def checksum_function(dbc_path):
    if os.path.basename(dbc_path).startswith("vw_mqb"):
        from opendbc.car.volkswagen.mqbcan import volkswagen_mqb_meb_checksum
        return volkswagen_mqb_meb_checksum
    return None


def opendbc_dbc(name, out_dir):
    """The opendbc DBC `name` copied to out_dir (generated first where opendbc generates it)."""
    import opendbc
    from opendbc.dbc.generator.generator import generate_all
    src = os.path.join(os.path.dirname(opendbc.__file__), "dbc", name + ".dbc")
    if os.path.exists(src):
        with open(src) as f:
            text = f.read()
    else:
        text = generate_all()[name]
    path = os.path.join(out_dir, name + ".dbc")
    with open(path, "w") as f:
        f.write(text)
    return path


def main():
    drive, dbc_name, map_path, out_path, out_dir = sys.argv[1:6]
    os.makedirs(out_dir, exist_ok=True)
    dbc_path = opendbc_dbc(dbc_name, out_dir)
    db = cantools.database.load_file(dbc_path, strict=False)
    with open(map_path, "rb") as f:
        smap = tomllib.load(f)
    radius = smap.get("rolling_radius_m", 1.0)
    fields = smap["fields"]
    checks = smap.get("messages", {})
    crc_of = checksum_function(dbc_path)
    by_message = {}
    for name, src in fields.items():
        by_message.setdefault(src["message"], []).append(name)
    tick = smap["tick"]
    order = sorted((m for m in by_message if m != tick), key=lambda m: db.get_message_by_name(m).frame_id)
    order.append(tick)
    counters = {m: 0 for m in checks}
    resolution = {}
    for name, src in fields.items():
        sig = db.get_message_by_name(src["message"]).get_signal_by_name(src["signal"])
        if name.startswith("wheel_pulses_"):
            # One tooth.
            resolution[name] = 2 * math.pi / src["teeth"]
            continue
        a, _ = si_per_unit(name, src.get("unit", sig.unit or ""), radius)
        resolution[name] = abs(sig.scale) * a * abs(src.get("scale", 1.0))

    start = 1_767_225_600.0  # 2026-01-01 00:00 UTC
    writer = writer_for(out_path)
    os.makedirs(out_dir, exist_ok=True)
    frames = 0
    with open(drive) as f_in, open(os.path.join(out_dir, "mapped.csv"), "w", newline="") as f_out:
        reader = csv.DictReader(f_in)
        mapped_columns = {CSV_COLUMN[n] for n in fields if n in CSV_COLUMN}
        # Wheel pulse counters: each wheel's rotation, integrated here from the drive's wheel
        # speeds (trapezoids), as the counter's count; every 97th frame of their message is
        # lost on the way, as on a real bus.
        angle = {}
        last = None
        sent = {}
        # The replay's reference: the mapped fields only (a column left out is a signal the
        # car does not have), with the time and the truth.
        kept = [c for c in reader.fieldnames
                if c == "time_s" or c in mapped_columns or c.startswith(("truth_", "road_class"))]
        out = csv.DictWriter(f_out, fieldnames=kept, extrasaction="ignore")
        out.writeheader()
        for row in reader:
            out.writerow(row)
            t_drive = float(row["time_s"])
            t = start + t_drive
            for name in fields:
                if name.startswith("wheel_pulses_"):
                    w = name[len("wheel_pulses_"):]
                    omega = float(row[f"wheel_speed_{w}_radps"] or 0.0)
                    prev_omega, prev_t = last[w] if last else (omega, t_drive)
                    angle[w] = angle.get(w, 0.0) + 0.5 * (omega + prev_omega) * (t_drive - prev_t)
            last = {w: (float(row[f"wheel_speed_{w}_radps"] or 0.0), t_drive)
                    for w in ("fl", "fr", "rl", "rr")}
            for mname in order:
                m = db.get_message_by_name(mname)
                values = {}
                for s in m.signals:
                    lo = s.minimum if s.minimum is not None else 0
                    hi = s.maximum if s.maximum is not None else 0
                    values[s.name] = min(max(0, lo), hi) if hi >= lo else 0
                for name in by_message[mname]:
                    src = fields[name]
                    sig = m.get_signal_by_name(src["signal"])
                    if name.startswith("wheel_pulses_"):
                        a = angle[name[len("wheel_pulses_"):]]
                        count = math.floor(a * src["teeth"] / (2 * math.pi))
                        values[src["signal"]] = count % src.get("modulus", 1 << sig.length)
                        if "invalid_if" in src:
                            values[src["invalid_if"]["signal"]] = 1 - min(1, src["invalid_if"].get("value", 1))
                        continue
                    cell = row[CSV_COLUMN[name]]
                    a, b = si_per_unit(name, src.get("unit", sig.unit or ""), radius)
                    scale = src.get("scale", 1.0)
                    if cell == "":
                        raws = src.get("invalid_raw")
                        if raws:
                            values[src["signal"]] = raws[0] * sig.scale + sig.offset
                        if "invalid_if" in src:
                            values[src["invalid_if"]["signal"]] = src["invalid_if"].get("value", 1)
                        if "valid_if" in src:
                            values[src["valid_if"]["signal"]] = 1 - min(1, src["valid_if"].get("value", 1))
                        continue
                    v = (float(cell) - b) / a / scale
                    if "sign" in src:
                        negative = src.get("sign_negative", 1)
                        values[src["sign"]] = negative if v < 0 else 1 - negative
                        v = abs(v)
                    lo, hi = sig.minimum, sig.maximum
                    if lo is not None and hi is not None and src.get("use_dbc_range", True):
                        v = min(max(v, lo), hi)
                    values[src["signal"]] = v
                    if "invalid_if" in src:
                        values[src["invalid_if"]["signal"]] = 1 - min(1, src["invalid_if"].get("value", 1))
                    if "valid_if" in src:
                        values[src["valid_if"]["signal"]] = src["valid_if"].get("value", 1)
                check = checks.get(mname)
                if check and "counter" in check:
                    values[check["counter"]] = counters[mname]
                data = bytearray(m.encode(values, strict=False))
                if check and "checksum" in check and crc_of is not None:
                    sig = m.get_signal_by_name(check["checksum"])
                    chk = crc_of(m.frame_id, sig, data)
                    values[check["checksum"]] = chk
                    data = bytearray(m.encode(values, strict=False))
                if check and "counter" in check:
                    size = m.get_signal_by_name(check["counter"]).length
                    counters[mname] = (counters[mname] + 1) % (1 << size)
                if any(n.startswith("wheel_pulses_") for n in by_message[mname]):
                    sent[mname] = sent.get(mname, 0) + 1
                    if sent[mname] % 97 == 0:
                        continue
                writer.on_message_received(can.Message(
                    timestamp=t, arbitration_id=m.frame_id, is_extended_id=m.is_extended_frame,
                    data=bytes(data), channel=0))
                frames += 1
    writer.stop()
    with open(os.path.join(out_dir, "resolution.json"), "w") as f:
        json.dump(resolution, f, indent=1)
    print(f"{frames} frames to {out_path}")


main()

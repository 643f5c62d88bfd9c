"""Writes corpus/fuzz_mcap/json_uncompressed.mcap: a small MCAP without
compression or summary (read linearly) whose JSON messages libFuzzer can
mutate directly, so that fuzz_mcap reaches the JSON scanner of
src/recording/json_fields.rs (the zstd seeds mostly stop at decompression).
Four messages on /fdr/air_data/airspeed: 16-17-digit decimals, null, -0.0,
whitespace, nested skipped values, a number as a string."""
import json
import os
import struct


def string(x):
    b = x.encode()
    return struct.pack("<I", len(b)) + b


def record(op, body):
    return bytes([op]) + struct.pack("<Q", len(body)) + body


MAGIC = b"\x89MCAP0\r\n"
out = MAGIC + record(1, string("") + string("fuzz-seed"))
schema = json.dumps({"type": "object", "properties": {
    "computed_airspeed_kt": {"type": ["number", "null"]},
    "mach": {"type": ["number", "null"]}}})
out += record(3, struct.pack("<H", 1) + string("fdr_air_data_airspeed") + string("jsonschema") + string(schema))
out += record(4, struct.pack("<HH", 1, 1) + string("/fdr/air_data/airspeed") + string("json") + struct.pack("<I", 0))
messages = [
    '{"computed_airspeed_kt":98.12345678901234,"mach":0.15000000000000002,"stamp":{"nanosec":125000000,"sec":12}}',
    '{"computed_airspeed_kt":null,"mach":1e-3,"stamp":{"nanosec":0,"sec":13}}',
    '{"mach":-0.0, "computed_airspeed_kt" : 120 , "x":[1,{"y":"z\\n"}],"stamp":{"sec":14}}',
    '{"computed_airspeed_kt":"121.5","mach":0.2}',
]
for i, m in enumerate(messages):
    t = (12 + i) * 10**9
    out += record(5, struct.pack("<HIQQ", 1, i, t, t) + m.encode())
out += record(0x0F, struct.pack("<I", 0))
out += record(2, struct.pack("<QQI", 0, 0, 0)) + MAGIC
os.makedirs("corpus/fuzz_mcap", exist_ok=True)
with open("corpus/fuzz_mcap/json_uncompressed.mcap", "wb") as f:
    f.write(out)

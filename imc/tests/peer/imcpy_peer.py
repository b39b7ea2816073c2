#!/usr/bin/env python3
"""Cross-check peer for the Rust IMC codec, over imcpy (DUNE's own C++ codec).

Driven by imc/tests/imcpy_cross_check.rs. Commands (JSON on stdin, JSON on stdout):
  packets  {"cases": [{"le": hex, "be": hex, "header": H, "msg": DESC}]}
           -> per case: imcpy's reading of both byte orders, imcpy's own serialization of DESC
              with header H, and md5/length of imcpy's serialize_fields().
  plandb   {"plans": [DESC of PlanSpecification]} -> per-plan md5/size and the database md5
           (md5 of per-plan md5s concatenated in plan_id order).
  lsf PATH  (no stdin) -> every packet of an LSF log (gzip'd if PATH ends in .gz), parsed in
           sequence with imcpy.Packet.deserialize.

DESC (from Rust): {"name": N, "id": I, "fields": [[field, {"u8"|"u16"|"u32"|"i32": int} |
  {"f32"|"f64": hex of big-endian bits} | {"text": str} | {"raw": hex} | {"msg": DESC|null} |
  {"list": [DESC]}], ...]}
DUMP (to Rust): {"name": N, "id": I, "fields": {field: int | {"float": hex of f64 bits} | str |
  {"raw": hex} | DUMP | null | [DUMP]}}
"""

import gzip
import hashlib
import json
import struct
import sys

import imcpy

HEADER_ATTRS = {"src", "src_ent", "dst", "dst_ent", "timestamp", "msg_id", "msg_name"}


def f64_hex(v):
    return struct.pack(">d", v).hex()


def dump_value(v):
    if v is None:
        return None
    if isinstance(v, bool):
        raise TypeError("unexpected bool field")
    if isinstance(v, int):
        return v
    if hasattr(type(v), "__members__"):  # pybind11 enum
        return int(v)
    if isinstance(v, float):
        return {"float": f64_hex(v)}
    if isinstance(v, str):
        return v
    if isinstance(v, (bytes, bytearray)):
        return {"raw": bytes(v).hex()}
    if isinstance(v, imcpy.Message):
        return dump_message(v)
    if hasattr(v, "__iter__") and hasattr(v, "append"):  # MessageList
        return [dump_message(m) for m in v]
    raise TypeError("cannot dump %r of type %s" % (v, type(v)))


def dump_message(m):
    fields = {}
    for name in dir(m):
        if name.startswith("_") or name in HEADER_ATTRS:
            continue
        v = getattr(m, name)
        if callable(v) and not isinstance(v, imcpy.Message):
            continue
        fields[name] = dump_value(v)
    return {"name": m.msg_name, "id": m.msg_id, "fields": fields}


def dump_header(m):
    return {
        "timestamp": f64_hex(m.timestamp),
        "src": m.src,
        "src_ent": m.src_ent,
        "dst": m.dst,
        "dst_ent": m.dst_ent,
    }


def read_packet(raw):
    try:
        m = imcpy.Packet.deserialize(raw)
    except Exception as e:  # report, let Rust fail with the reason
        return {"error": "%s: %s" % (type(e).__name__, e)}
    if m is None:
        return {"error": "imcpy returned no message"}
    return {"header": dump_header(m), "msg": dump_message(m)}


def build_value(tv):
    (tag, v), = tv.items()
    if tag in ("u8", "u16", "u32", "i32"):
        return v
    if tag == "f32":
        return struct.unpack(">f", bytes.fromhex(v))[0]
    if tag == "f64":
        return struct.unpack(">d", bytes.fromhex(v))[0]
    if tag == "text":
        return v
    if tag == "raw":
        return bytes.fromhex(v)
    if tag == "msg":
        return None if v is None else build_message(v)
    raise ValueError("unknown tag %s" % tag)


def build_message(desc):
    m = getattr(imcpy, desc["name"])()
    for name, tv in desc["fields"]:
        if "list" in tv:
            lst = getattr(m, name)
            for item in tv["list"]:
                lst.append(build_message(item))
        else:
            setattr(m, name, build_value(tv))
    return m


def set_header(m, h):
    m.timestamp = struct.unpack(">d", bytes.fromhex(h["timestamp"]))[0]
    m.src = h["src"]
    m.src_ent = h["src_ent"]
    m.dst = h["dst"]
    m.dst_ent = h["dst_ent"]


def cmd_packets(req):
    out = []
    for case in req["cases"]:
        res = {
            "le": read_packet(bytes.fromhex(case["le"])),
            "be": read_packet(bytes.fromhex(case["be"])),
        }
        try:
            m = build_message(case["msg"])
            set_header(m, case["header"])
            fields = bytes(m.serialize_fields())
            res["built"] = bytes(imcpy.Packet.serialize(m)).hex()
            res["fields_md5"] = hashlib.md5(fields).hexdigest()
            res["fields_len"] = len(fields)
        except Exception as e:
            res["build_error"] = "%s: %s" % (type(e).__name__, e)
        out.append(res)
    return out


def cmd_plandb(req):
    plans = []
    for desc in req["plans"]:
        spec = build_message(desc)
        fields = bytes(spec.serialize_fields())
        plans.append((spec.plan_id, hashlib.md5(fields).digest(), len(fields)))
    plans.sort(key=lambda p: p[0].encode("utf-8"))
    db = hashlib.md5(b"".join(p[1] for p in plans)).hexdigest()
    return {"plans": [{"plan_id": p[0], "md5": p[1].hex(), "size": p[2]} for p in plans], "db_md5": db}


def cmd_lsf(path):
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rb") as f:
        data = f.read()
    out = []
    at = 0
    while at < len(data):
        if len(data) - at < 20:
            out.append({"offset": at, "error": "truncated header"})
            break
        sync, = struct.unpack_from("<H", data, at)
        fmt = "<H" if sync == 0xFE54 else ">H"
        size, = struct.unpack_from(fmt, data, at + 4)
        total = 20 + size + 2
        rec = read_packet(data[at:at + total])
        rec["offset"] = at
        out.append(rec)
        at += total
    return out


def main():
    cmd = sys.argv[1] if len(sys.argv) > 1 else ""
    if cmd == "packets":
        result = cmd_packets(json.load(sys.stdin))
    elif cmd == "plandb":
        result = cmd_plandb(json.load(sys.stdin))
    elif cmd == "lsf" and len(sys.argv) > 2:
        result = cmd_lsf(sys.argv[2])
    else:
        sys.exit("usage: imcpy_peer.py packets|plandb < request.json, or imcpy_peer.py lsf PATH")
    json.dump(result, sys.stdout)


if __name__ == "__main__":
    main()

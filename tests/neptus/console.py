"""A Neptus console emulated on imcpy (DUNE's own C++ IMC codec), driven by tests/tests/neptus.rs.

It listens for Announce on 127.0.0.1 ANNOUNCE..ANNOUNCE+4, heartbeats every vehicle it finds at 1 Hz
from its own UDP socket, and checks what Neptus relies on: the vehicle counts as connected (3
messages in 3 s), PlanDB SET / GET_INFO (md5 of the plan's payload) / GET_STATE, PlanControl
START (EXECUTING, EstimatedState moving toward the first Goto), pause / resume text commands,
STOP, malformed datagrams dropped while the bridge keeps serving, and Abort (BLOCKED).
Scenario `station` flies Goto -> StationKeeping and checks the hold; `upload` stores a plan and
`synced` checks, without uploading, that the bridge still has it (across a gateway restart).
`payloads` plans as Neptus does for a LAUV (every maneuver's start actions set the payloads with
SetEntityParameters: Sidescan on, Camera, Multibeam, LBL, Path Control), checks the plan is
accepted and in sync, starts it, sees the vehicle fly with the Sidescan entity active, stops it,
and checks both PlanControl replies name the plan. `progress` flies one Goto and reads plan
progress above 0 and growing. `trust` runs a second console from 127.0.0.2 (off the gateway's
allow-list) that cannot store or start a plan while the first one can.

usage: console.py --announce-base PORT --vehicles N --service-ports FIRST-LAST
                  [--scenario full|discover|station|upload|synced|payloads|progress|trust]
                  [--plan-id ID] [--hold-s S]
Prints one JSON object; exits 1 with {"ok": false, "error": ...} on the first failed check.
"""

import argparse
import hashlib
import json
import math
import select
import socket
import sys
import time

import imcpy

CONSOLE_ADDRESS = 0x4001
CONSOLE_NAME = "kelpie-test-ccu"
NOT_CONNECTING = {"Announce", "EntityList"}
# How long to wait for busy announce ports (held by another run of the test).
BIND_WAIT_S = 60.0
# A vehicle this close to a station is on it: SAM's 1.5 m waypoint tolerance plus about a metre to stop.
ON_STATION_M = 3.0
# The hold's clock starts when the vehicle is this close: its arrival tolerance (SAM's default
# waypoint tolerance; the full-stack vehicle's, whose turning circle makes 1.5 m orbit).
HOLD_STARTS_M = 5.0
# Longest wait for a started vehicle to make way toward its first Goto, s (a GPS fix at the
# surface first, then the dive).
MOVE_WAIT_S = 90.0


class Failure(Exception):
    pass


class Vehicle:
    def __init__(self, address, name, host, port):
        self.address = address
        self.name = name
        self.target = (host, port)
        self.inbox = []  # (receive time, message)

    def received(self, kind=None, since=0.0):
        return [m for (t, m) in self.inbox if t >= since and (kind is None or type(m).__name__ == kind)]


class Console:
    def __init__(self, announce_base, service_ports, bind_ip="127.0.0.1"):
        self.announce = []
        deadline = time.time() + BIND_WAIT_S
        for port in range(announce_base, announce_base + 5):
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            while True:
                try:
                    s.bind(("127.0.0.1", port))
                    break
                except OSError as e:
                    # Another console (a parallel run of the test) holds it: take turns.
                    if time.time() > deadline:
                        raise Failure("cannot listen for Announce on 127.0.0.1:%d (%s); is Neptus running?" % (port, e))
                    time.sleep(0.2)
            self.announce.append(s)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((bind_ip, 0))
        self.others = []  # further consoles (Stranger) pumped with this one
        self.service_ports = service_ports
        self.vehicles = {}
        self.last_heartbeat = 0.0
        self.request_id = 100
        self.ignored_announces = 0

    # -- transport -------------------------------------------------------------------------
    def send(self, vehicle, msg):
        msg.src = CONSOLE_ADDRESS
        msg.src_ent = 0xFF
        msg.dst = vehicle.address
        msg.dst_ent = 0xFF
        msg.set_timestamp_now()
        self.sock.sendto(bytes(imcpy.Packet.serialize(msg)), vehicle.target)

    def send_raw(self, vehicle, data):
        self.sock.sendto(data, vehicle.target)

    def on_announce(self, data):
        msg = imcpy.Packet.deserialize(data)
        if not isinstance(msg, imcpy.Announce):
            return
        for service in msg.services.split(";"):
            if service.startswith("imc+udp://"):
                hostport = service[len("imc+udp://"):].rstrip("/")
                host, port = hostport.rsplit(":", 1)
                port = int(port)
                if not (self.service_ports[0] <= port <= self.service_ports[1]):
                    self.ignored_announces += 1  # another gateway on this machine
                    return
                if msg.src not in self.vehicles:
                    self.vehicles[msg.src] = Vehicle(msg.src, msg.sys_name, host, port)

    def pump(self, seconds):
        deadline = time.time() + seconds
        while True:
            now = time.time()
            if now - self.last_heartbeat >= 1.0:
                self.last_heartbeat = now
                for v in self.vehicles.values():
                    hb = imcpy.Heartbeat()
                    self.send(v, hb)
            if now >= deadline:
                return
            for other in self.others:
                other.heartbeat(now)
            socks = self.announce + [self.sock] + [o.sock for o in self.others]
            ready, _, _ = select.select(socks, [], [], min(0.05, deadline - now))
            for s in ready:
                data, _ = s.recvfrom(65536)
                other = next((o for o in self.others if o.sock is s), None)
                if other is not None:
                    other.on_datagram(data)
                elif s is self.sock:
                    try:
                        msg = imcpy.Packet.deserialize(data)
                    except Exception as e:
                        raise Failure("imcpy cannot parse a datagram from the bridge: %s" % e)
                    v = self.vehicles.get(msg.src)
                    if v is not None:
                        v.inbox.append((time.time(), msg))
                else:
                    self.on_announce(data)

    def wait_for(self, what, timeout, probe):
        deadline = time.time() + timeout
        while time.time() < deadline:
            value = probe()
            if value:
                return value
            self.pump(0.05)
        raise Failure("timed out after %.0f s waiting for %s" % (timeout, what))

    def next_request_id(self):
        self.request_id += 1
        return self.request_id

    def reply(self, vehicle, kind, request_id, since, timeout=10.0):
        def probe():
            for m in vehicle.received(kind, since):
                if m.request_id == request_id and int(m.type) != 0:
                    return m
            return None
        return self.wait_for("%s reply %d from %s" % (kind, request_id, vehicle.name), timeout, probe)

    def text_reply(self, vehicle, prefix, since):
        def probe():
            for m in vehicle.received("TextMessage", since):
                if m.text.startswith(prefix):
                    return m.text
            return None
        return self.wait_for("a %r reply from %s" % (prefix, vehicle.name), 10.0, probe)

    def plan_state(self, vehicle, since, accept, what, timeout=15.0):
        def probe():
            for m in vehicle.received("PlanControlState", since):
                if accept(m):
                    return m
            return None
        return self.wait_for("%s from %s" % (what, vehicle.name), timeout, probe)


def goto(lat, lon, depth):
    g = imcpy.Goto()
    g.timeout = 1000
    g.lat = lat
    g.lon = lon
    g.z = depth
    g.z_units = 1  # DEPTH
    g.speed = 1.5
    g.speed_units = 0  # m/s
    return g


def two_goto_plan(plan_id, lat, lon):
    """Two Gotos: 60 m north of the vehicle, then 60 m north-east of that."""
    m_per_rad = 6371000.0
    north = 60.0 / m_per_rad
    east = 60.0 / (m_per_rad * math.cos(lat))
    spec = imcpy.PlanSpecification()
    spec.plan_id = plan_id
    spec.start_man_id = "1"
    for man_id, (la, lo) in (("1", (lat + north, lon)), ("2", (lat + 2 * north, lon + east))):
        pm = imcpy.PlanManeuver()
        pm.maneuver_id = man_id
        pm.data = goto(la, lo, 1.5)
        spec.maneuvers.append(pm)
    t = imcpy.PlanTransition()
    t.source_man = "1"
    t.dest_man = "2"
    t.conditions = "ManeuverIsDone"
    spec.transitions.append(t)
    return spec, (lat + north, lon)


def offset(lat, lon, north_m, east_m):
    m_per_rad = 6371000.0
    return lat + north_m / m_per_rad, lon + east_m / (m_per_rad * math.cos(lat))


def station_keeping(lat, lon, radius, duration):
    sk = imcpy.StationKeeping()
    sk.lat = lat
    sk.lon = lon
    sk.z = 0.0
    sk.z_units = 1  # DEPTH: 0 is the surface
    sk.radius = radius
    sk.duration = duration
    sk.speed = 1.5
    sk.speed_units = 0  # m/s
    return sk


def station_plan(plan_id, lat, lon, radius, duration):
    """A Goto 60 m north of the vehicle (farther than its turning circle), then StationKeeping
    40 m north of that."""
    spec = imcpy.PlanSpecification()
    spec.plan_id = plan_id
    spec.start_man_id = "1"
    goto_at = offset(lat, lon, 60.0, 0.0)
    station_at = offset(lat, lon, 100.0, 0.0)
    for man_id, data in (("1", goto(goto_at[0], goto_at[1], 1.5)),
                         ("2", station_keeping(station_at[0], station_at[1], radius, duration))):
        pm = imcpy.PlanManeuver()
        pm.maneuver_id = man_id
        pm.data = data
        spec.maneuvers.append(pm)
    t = imcpy.PlanTransition()
    t.source_man = "1"
    t.dest_man = "2"
    t.conditions = "ManeuverIsDone"
    spec.transitions.append(t)
    return spec, station_at


def distance_m(lat1, lon1, lat2, lon2):
    dn = (lat2 - lat1) * 6371000.0
    de = (lon2 - lon1) * 6371000.0 * math.cos(lat1)
    return math.hypot(dn, de)


def check_connected(console, v):
    """Neptus counts a vehicle as connected after 3 messages (not Announce or EntityList) in 3 s."""
    start = time.time()
    console.pump(3.0)
    counted = [m for m in v.received(since=start) if type(m).__name__ not in NOT_CONNECTING]
    if len(counted) < 3:
        raise Failure("%s sent only %d messages in 3 s" % (v.name, len(counted)))
    kinds = sorted({type(m).__name__ for m in counted})
    states = v.received("EstimatedState", since=start)
    rate = len(states) / 3.0
    if not (2.0 <= rate <= 5.5):
        raise Failure("%s: EstimatedState at %.1f Hz, not 2-5 Hz" % (v.name, rate))
    s = states[-1]
    if (s.x, s.y, s.z) != (0.0, 0.0, 0.0):
        raise Failure("%s: EstimatedState offsets x,y,z = %r, expected zeros" % (v.name, (s.x, s.y, s.z)))
    # A full-stack vehicle waits at the surface for a plan: READY, not EXECUTING.
    plan_states = v.received("PlanControlState", since=start)
    if not plan_states or int(plan_states[-1].state) != 1:
        raise Failure("%s: before any plan PlanControlState is %r, want READY" % (
            v.name, [int(m.state) for m in plan_states[-1:]]))
    return {"messages_in_3s": len(counted), "kinds": kinds, "estimated_state_hz": rate,
            "plan_state": "READY"}


def check_plan_db(console, v, spec):
    since = time.time()
    rid = console.next_request_id()
    db = imcpy.PlanDB()
    db.type = 0
    db.op = 0  # SET
    db.request_id = rid
    db.plan_id = spec.plan_id
    db.arg = spec
    console.send(v, db)
    r = console.reply(v, "PlanDB", rid, since)
    if int(r.type) != 1 or int(r.op) != 0 or r.plan_id != spec.plan_id:
        raise Failure("%s: PlanDB SET answered type %d op %d plan %r: %s" % (v.name, int(r.type), int(r.op), r.plan_id, r.info))
    expected = hashlib.md5(bytes(spec.serialize_fields())).hexdigest()
    rid = console.next_request_id()
    db = imcpy.PlanDB()
    db.type = 0
    db.op = 3  # GET_INFO
    db.request_id = rid
    db.plan_id = spec.plan_id
    console.send(v, db)
    r = console.reply(v, "PlanDB", rid, since)
    if int(r.type) != 1 or not isinstance(r.arg, imcpy.PlanDBInformation):
        raise Failure("%s: GET_INFO failed: %s" % (v.name, r.info))
    got = bytes(r.arg.md5).hex()
    if got != expected:
        raise Failure("%s: plan not synchronized: md5 %s, payload md5 %s" % (v.name, got, expected))
    rid = console.next_request_id()
    db = imcpy.PlanDB()
    db.type = 0
    db.op = 5  # GET_STATE
    db.request_id = rid
    console.send(v, db)
    r = console.reply(v, "PlanDB", rid, since)
    if int(r.type) != 1 or not isinstance(r.arg, imcpy.PlanDBState):
        raise Failure("%s: GET_STATE failed: %s" % (v.name, r.info))
    listed = [p.plan_id for p in r.arg.plans_info]
    if spec.plan_id not in listed:
        raise Failure("%s: GET_STATE does not list %s: %r" % (v.name, spec.plan_id, listed))
    db_md5 = hashlib.md5(b"".join(bytes(p.md5) for p in r.arg.plans_info)).hexdigest()
    if bytes(r.arg.md5).hex() != db_md5:
        raise Failure("%s: PlanDBState md5 is not the md5 of the plans' md5s" % v.name)
    return {"md5": got, "plans_listed": listed}


def plan_control(console, v, op, plan_id):
    since = time.time()
    rid = console.next_request_id()
    pc = imcpy.PlanControl()
    pc.type = 0
    pc.op = op
    pc.request_id = rid
    pc.plan_id = plan_id
    console.send(v, pc)
    r = console.reply(v, "PlanControl", rid, since)
    return r, since


def text(console, v, words):
    since = time.time()
    t = imcpy.TextMessage()
    t.origin = CONSOLE_NAME
    t.text = words
    console.send(v, t)
    return since


def check_mission(console, v, spec, first_goto):
    r, since = plan_control(console, v, 0, spec.plan_id)  # START
    if int(r.type) != 1:
        raise Failure("%s: START failed: %s" % (v.name, r.info))
    executing = console.plan_state(
        v, since, lambda m: int(m.state) == 3 and m.plan_id == spec.plan_id, "PlanControlState EXECUTING")
    # EstimatedState moves toward the first Goto (the full stack first waits at the surface
    # for a GPS fix, at least 20 s, so allow it MOVE_WAIT_S).
    started = time.time()
    console.pump(1.0)
    states = v.received("EstimatedState", since=started)
    if not states:
        raise Failure("%s: no EstimatedState after START" % v.name)
    d0 = distance_m(states[0].lat, states[0].lon, *first_goto)

    def closer():
        for m in v.received("EstimatedState", since=started):
            if distance_m(m.lat, m.lon, *first_goto) < d0 - 2.0:
                return m
        return None
    try:
        moved = console.wait_for("%s moving toward the first Goto" % v.name, MOVE_WAIT_S, closer)
    except Failure:
        last = v.received("EstimatedState", since=started)[-1]
        raise Failure("%s: not moving toward the first Goto (%.1f m -> %.1f m)" % (
            v.name, d0, distance_m(last.lat, last.lon, *first_goto)))
    d1 = distance_m(moved.lat, moved.lon, *first_goto)
    since = text(console, v, "pause")
    paused = console.text_reply(v, "pause:", since)
    if not paused.startswith("pause: done"):
        raise Failure("%s: pause refused: %s" % (v.name, paused))
    since = text(console, v, "resume %s 1" % spec.plan_id)
    resumed = console.text_reply(v, "resume:", since)
    if not resumed.startswith("resume: done"):
        raise Failure("%s: resume refused: %s" % (v.name, resumed))
    r, since = plan_control(console, v, 1, "")  # STOP
    if int(r.type) != 1:
        raise Failure("%s: STOP failed: %s" % (v.name, r.info))
    console.plan_state(v, since, lambda m: int(m.state) == 1, "PlanControlState READY after STOP")
    return {"man_id": executing.man_id, "approach_m": [round(d0, 1), round(d1, 1)],
            "pause": paused, "resume": resumed}


def check_station(console, v, hold_s):
    """Goto -> StationKeeping(radius 10 m, hold_s): the vehicle reaches the station, stays within
    the radius while PlanControlState stays EXECUTING on the StationKeeping, and the plan ends
    (READY, SUCCESS) hold_s after the vehicle reached the station: not sooner, and not much later
    (15 s of slack for a loaded machine)."""
    radius = 10.0
    state = console.wait_for("a position from %s" % v.name, 10.0, lambda: v.received("EstimatedState"))[-1]
    spec, station = station_plan("station-" + v.name, state.lat, state.lon, radius, hold_s)
    check_plan_db(console, v, spec)
    r, since = plan_control(console, v, 0, spec.plan_id)  # START
    if int(r.type) != 1:
        raise Failure("%s: START failed: %s" % (v.name, r.info))
    try:
        console.plan_state(v, since, lambda m: int(m.state) == 3 and m.man_id == "2",
                           "PlanControlState EXECUTING the StationKeeping", timeout=120.0)
    except Failure as e:
        last = v.received("PlanControlState", since)[-1:]
        pos = v.received("EstimatedState", since)[-1:]
        raise Failure("%s; last PlanControlState %r; %r m from the station" % (
            e, [(int(m.state), m.man_id, m.plan_id, m.plan_progress) for m in last],
            [round(distance_m(m.lat, m.lon, *station), 1) for m in pos]))

    def within(metres):
        def probe():
            for (t, m) in v.inbox:
                if t >= since and type(m).__name__ == "EstimatedState" \
                        and distance_m(m.lat, m.lon, *station) <= metres:
                    return t
            return None
        return probe
    arrived = console.wait_for("%s within %.0f m of the station" % (v.name, radius), 120.0, within(radius))
    # On station: inside SAM's 1.5 m waypoint tolerance plus the metre it takes to stop.
    hold_started = console.wait_for("%s at the station" % v.name, 30.0, within(HOLD_STARTS_M))
    on_station = console.wait_for("%s on the station" % v.name, 30.0, within(ON_STATION_M))
    done = console.plan_state(v, arrived, lambda m: int(m.state) != 3, "the end of the hold",
                              timeout=hold_s + 90.0)
    done_t = [t for (t, m) in v.inbox if m is done][0]
    if int(done.state) != 1 or int(done.last_outcome) != 1:
        raise Failure("%s: after the hold PlanControlState is %d, outcome %d (want READY, SUCCESS)"
                      % (v.name, int(done.state), int(done.last_outcome)))
    held = done_t - hold_started
    if not hold_s - 1.0 <= held <= hold_s + 15.0:
        raise Failure("%s: the plan ended %.1f s after the vehicle reached the station, not after the %d s hold"
                      % (v.name, held, hold_s))
    during = [m for (t, m) in v.inbox if arrived <= t < done_t]
    states = [m for m in during if type(m).__name__ == "PlanControlState"]
    if not states or any(int(m.state) != 3 or m.man_id != "2" for m in states):
        raise Failure("%s: during the hold PlanControlState was %r" % (
            v.name, sorted({(int(m.state), m.man_id) for m in states})))
    holding = [m for (t, m) in v.inbox if on_station <= t < done_t]
    offsets = [distance_m(m.lat, m.lon, *station) for m in holding if type(m).__name__ == "EstimatedState"]
    if not offsets or max(offsets) > radius:
        raise Failure("%s: left the %.0f m station circle while holding (up to %.1f m)"
                      % (v.name, radius, max(offsets or [float("nan")])))
    return {"held_s": round(held, 1), "max_offset_m": round(max(offsets), 1),
            "plan_states_during_hold": len(states), "positions_during_hold": len(offsets)}


def plan_db_request(console, v, op, plan_id):
    since = time.time()
    rid = console.next_request_id()
    db = imcpy.PlanDB()
    db.type = 0
    db.op = op
    db.request_id = rid
    db.plan_id = plan_id
    console.send(v, db)
    return console.reply(v, "PlanDB", rid, since)


def check_synced(console, v, plan_id):
    """Without uploading: the bridge lists plan_id, GET gives a plan whose payload MD5 is the
    md5 GET_INFO reports (what Neptus compares), and that md5 is returned for the test to compare."""
    state = plan_db_request(console, v, 5, "")  # GET_STATE
    if int(state.type) != 1 or not isinstance(state.arg, imcpy.PlanDBState):
        raise Failure("%s: GET_STATE failed: %s" % (v.name, state.info))
    listed = [p.plan_id for p in state.arg.plans_info]
    if plan_id not in listed:
        raise Failure("%s: GET_STATE does not list %s: %r" % (v.name, plan_id, listed))
    info = plan_db_request(console, v, 3, plan_id)  # GET_INFO
    if int(info.type) != 1 or not isinstance(info.arg, imcpy.PlanDBInformation):
        raise Failure("%s: GET_INFO %s failed: %s" % (v.name, plan_id, info.info))
    got = plan_db_request(console, v, 2, plan_id)  # GET
    if int(got.type) != 1 or not isinstance(got.arg, imcpy.PlanSpecification):
        raise Failure("%s: GET %s failed: %s" % (v.name, plan_id, got.info))
    md5 = bytes(info.arg.md5).hex()
    if hashlib.md5(bytes(got.arg.serialize_fields())).hexdigest() != md5:
        raise Failure("%s: the plan GET returns does not hash to GET_INFO's md5" % v.name)
    return {"md5": md5, "plans_listed": listed, "maneuvers": len(got.arg.maneuvers),
            "change_time": info.arg.change_time}


def check_malformed(console, v):
    junk = [b"", b"not imc at all", b"\x54\xfe" + b"\x00" * 10, bytes(range(256)) * 3]
    hb = imcpy.Heartbeat()
    hb.src, hb.dst, hb.src_ent, hb.dst_ent = CONSOLE_ADDRESS, v.address, 0xFF, 0xFF
    bad_crc = bytearray(imcpy.Packet.serialize(hb))
    bad_crc[-1] ^= 0xFF
    junk.append(bytes(bad_crc))
    for j in junk:
        console.send_raw(v, j)
    since = text(console, v, "stats")
    stats = console.text_reply(v, "received=", since)
    fields = dict(kv.split("=") for kv in stats.split())
    if int(fields["malformed"]) < len(junk):
        raise Failure("%s: %d malformed datagrams sent, bridge counted %s" % (v.name, len(junk), fields["malformed"]))
    # Still serving: EntityList QUERY is answered.
    since = time.time()
    q = imcpy.EntityList()
    q.op = 1
    q.list = ""
    console.send(v, q)
    report = console.wait_for("EntityList REPORT from %s" % v.name, 5.0,
                              lambda: [m for m in v.received("EntityList", since) if int(m.op) == 0])
    return {"sent": len(junk), "stats": stats, "entities": report[0].list}


def check_abort(console, v):
    since = time.time()
    console.send(v, imcpy.Abort())
    console.plan_state(v, since, lambda m: int(m.state) == 0, "PlanControlState BLOCKED after Abort")
    vs = console.wait_for("VehicleState ERROR from %s" % v.name, 5.0,
                          lambda: [m for m in v.received("VehicleState", since) if int(m.op_mode) == 2])
    return {"blocked": True, "last_error": vs[-1].last_error}


class Stranger:
    """A second console on its own address (127.0.0.2), pumped by the first console's loop."""

    def __init__(self, bind_ip, address):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((bind_ip, 0))
        self.address = address
        self.inbox = []
        self.targets = []
        self.last_heartbeat = 0.0

    def send(self, vehicle, msg):
        msg.src = self.address
        msg.src_ent = 0xFF
        msg.dst = vehicle.address
        msg.dst_ent = 0xFF
        msg.set_timestamp_now()
        self.sock.sendto(bytes(imcpy.Packet.serialize(msg)), vehicle.target)

    def heartbeat(self, now):
        if now - self.last_heartbeat >= 1.0:
            self.last_heartbeat = now
            for v in self.targets:
                self.send(v, imcpy.Heartbeat())

    def on_datagram(self, data):
        try:
            self.inbox.append((time.time(), imcpy.Packet.deserialize(data)))
        except Exception as e:
            raise Failure("imcpy cannot parse a datagram to the second console: %s" % e)

    def received(self, kind, since=0.0):
        return [m for (t, m) in self.inbox if t >= since and type(m).__name__ == kind]


def entity_parameters(entity, params):
    sep = imcpy.SetEntityParameters()
    sep.name = entity
    for name, value in params:
        p = imcpy.EntityParameter()
        p.name = name
        p.value = value
        sep.params.append(p)
    return sep


def lauv_payloads(sidescan):
    """What Neptus puts in each maneuver's start actions for a LAUV with a sidescan, a camera, a
    multibeam and LBL: one SetEntityParameters per payload, every maneuver setting of each."""
    return [
        entity_parameters("Sidescan", [("Active", "true" if sidescan else "false"),
                                       ("Frequency", "770"), ("Range", "30")]),
        entity_parameters("Camera", [("Active", "false")]),
        entity_parameters("Multibeam", [("Active", "false"), ("Range", "20")]),
        entity_parameters("LBL", [("Active", "false")]),
        entity_parameters("Path Control", [("Bottom Track -- Minimum Depth", "0.0")]),
    ]


def payload_plan(plan_id, lat, lon):
    """The two-Goto plan of two_goto_plan, made as Neptus makes it for a LAUV: the sidescan on
    during the first Goto, off during the second."""
    spec, first = two_goto_plan(plan_id, lat, lon)
    for pm, sidescan in zip(spec.maneuvers, (True, False)):
        for action in lauv_payloads(sidescan):
            pm.start_actions.append(action)
    return spec, first


def entity_id(console, v, label):
    since = time.time()
    q = imcpy.EntityList()
    q.op = 1
    q.list = ""
    console.send(v, q)
    report = console.wait_for("EntityList REPORT from %s" % v.name, 5.0,
                              lambda: [m for m in v.received("EntityList", since) if int(m.op) == 0])
    for item in report[0].list.split(";"):
        name, _, ent = item.partition("=")
        if name == label:
            return int(ent)
    raise Failure("%s lists no %s entity: %r" % (v.name, label, report[0].list))


def wait_moving(console, v, first_goto, since):
    console.pump(1.0)
    states = v.received("EstimatedState", since=since)
    if not states:
        raise Failure("%s: no EstimatedState after START" % v.name)
    d0 = distance_m(states[0].lat, states[0].lon, *first_goto)

    def closer():
        for m in v.received("EstimatedState", since=since):
            if distance_m(m.lat, m.lon, *first_goto) < d0 - 2.0:
                return m
        return None
    moved = console.wait_for("%s moving toward the first Goto" % v.name, MOVE_WAIT_S, closer)
    return d0, distance_m(moved.lat, moved.lon, *first_goto)


def check_payloads(console, v):
    state = console.wait_for("a position from %s" % v.name, 10.0, lambda: v.received("EstimatedState"))[-1]
    spec, first_goto = payload_plan("survey-" + v.name, state.lat, state.lon)
    db = check_plan_db(console, v, spec)
    sidescan = entity_id(console, v, "Sidescan")
    r, since = plan_control(console, v, 0, spec.plan_id)  # START
    if int(r.type) != 1:
        raise Failure("%s: START failed: %s" % (v.name, r.info))
    start_names = r.plan_id
    console.plan_state(v, since, lambda m: int(m.state) == 3 and m.plan_id == spec.plan_id,
                       "PlanControlState EXECUTING")
    d0, d1 = wait_moving(console, v, first_goto, since)
    moving = time.time()
    console.pump(2.5)
    active = [m for (t, m) in v.inbox if t >= moving and type(m).__name__ == "EntityActivationState"
              and m.src_ent == sidescan]
    if not active or int(active[-1].state) != 1:
        raise Failure("%s: the Sidescan entity (%d) is not ACTIVE on the first Goto: %r" % (
            v.name, sidescan, [int(m.state) for m in active]))
    r, since = plan_control(console, v, 1, "")  # STOP, as Neptus sends it: no plan_id
    if int(r.type) != 1:
        raise Failure("%s: STOP failed: %s" % (v.name, r.info))
    stop_names = r.plan_id
    if start_names != spec.plan_id or stop_names != spec.plan_id:
        raise Failure("%s: the replies name %r (START) and %r (STOP), not %r" % (
            v.name, start_names, stop_names, spec.plan_id))
    console.plan_state(v, since, lambda m: int(m.state) == 1, "PlanControlState READY after STOP")
    return {"plan_id": spec.plan_id, "md5": db["md5"], "sidescan_entity": sidescan,
            "sidescan_active": True, "approach_m": [round(d0, 1), round(d1, 1)],
            "start_reply_plan": start_names, "stop_reply_plan": stop_names,
            "console_port": console.sock.getsockname()[1]}


def check_progress(console, v):
    """One Goto 100 m away, flown to its end: once the vehicle makes way, PlanControlState's
    plan_progress is above 0 and grows (never falls back) until the plan completes, and man_eta
    shrinks."""
    state = console.wait_for("a position from %s" % v.name, 10.0, lambda: v.received("EstimatedState"))[-1]
    spec = imcpy.PlanSpecification()
    spec.plan_id = "one-goto-" + v.name
    spec.start_man_id = "1"
    target = offset(state.lat, state.lon, 100.0, 0.0)
    pm = imcpy.PlanManeuver()
    pm.maneuver_id = "1"
    pm.data = goto(target[0], target[1], 1.5)
    spec.maneuvers.append(pm)
    check_plan_db(console, v, spec)
    r, since = plan_control(console, v, 0, spec.plan_id)
    if int(r.type) != 1:
        raise Failure("%s: START failed: %s" % (v.name, r.info))
    wait_moving(console, v, target, since)
    moving = time.time()
    done = console.plan_state(v, moving, lambda m: int(m.state) != 3, "the end of the only Goto",
                              timeout=150.0)
    if int(done.last_outcome) != 1:
        raise Failure("%s: the Goto ended with outcome %d, not SUCCESS" % (v.name, int(done.last_outcome)))
    done_t = [t for (t, m) in v.inbox if m is done][0]
    flown = [m for (t, m) in v.inbox if moving <= t < done_t and type(m).__name__ == "PlanControlState"
             and int(m.state) == 3 and m.plan_id == spec.plan_id]
    progress = [round(m.plan_progress, 1) for m in flown]
    if len(flown) < 3:
        raise Failure("%s: only %d PlanControlState while flying" % (v.name, len(flown)))
    if any(b < a for a, b in zip(progress, progress[1:])):
        raise Failure("%s: plan_progress fell back: %r" % (v.name, progress))
    positive = [p for p in progress if p > 0.0]
    if not positive or positive[-1] <= positive[0]:
        raise Failure("%s: plan_progress not above 0 and growing on the only Goto: %r" % (v.name, progress))
    etas = [m.man_eta for m in flown if m.man_eta >= 0]
    if len(etas) < 2 or etas[-1] >= etas[0]:
        raise Failure("%s: man_eta did not shrink: %r" % (v.name, etas))
    return {"first": positive[0], "later": positive[-1], "samples": len(progress),
            "man_eta": [etas[0], etas[-1]], "man_id": flown[-1].man_id}


def check_trust(console, v, stranger):
    """The stranger (127.0.0.2, off the allow-list) watches but cannot store or start a plan; the
    allowed console then stores and starts the same plan."""
    stranger.targets.append(v)
    console.pump(3.0)
    if not stranger.received("EstimatedState"):
        raise Failure("%s: the second console gets no telemetry (watching needs no allow-list)" % v.name)
    state = v.received("EstimatedState")[-1]
    spec, _ = two_goto_plan("trusted-" + v.name, state.lat, state.lon)
    since = time.time()
    db = imcpy.PlanDB()
    db.type = 0
    db.op = 0  # SET
    db.request_id = 901
    db.plan_id = spec.plan_id
    db.arg = spec
    stranger.send(v, db)
    pc = imcpy.PlanControl()
    pc.type = 0
    pc.op = 0  # START
    pc.request_id = 902
    pc.plan_id = spec.plan_id
    stranger.send(v, pc)

    def refused():
        dbs = [m for m in stranger.received("PlanDB", since) if m.request_id == 901]
        pcs = [m for m in stranger.received("PlanControl", since) if m.request_id == 902]
        return (dbs[0], pcs[0]) if dbs and pcs else None
    db_r, pc_r = console.wait_for("the refusals to the second console", 10.0, refused)
    if int(db_r.type) != 2 or int(pc_r.type) != 2:
        raise Failure("%s: the second console's SET/START were answered %d/%d, not FAILURE" % (
            v.name, int(db_r.type), int(pc_r.type)))
    listed = check_synced_plans(console, v)
    if spec.plan_id in listed:
        raise Failure("%s: a refused SET stored %s" % (v.name, spec.plan_id))
    check_plan_db(console, v, spec)
    r, since = plan_control(console, v, 0, spec.plan_id)
    if int(r.type) != 1:
        raise Failure("%s: the allowed console's START failed: %s" % (v.name, r.info))
    console.plan_state(v, since, lambda m: int(m.state) == 3 and m.plan_id == spec.plan_id,
                       "EXECUTING for the allowed console")
    plan_control(console, v, 1, "")
    return {"refused_info": pc_r.info, "stranger_port": stranger.sock.getsockname()[1],
            "console_port": console.sock.getsockname()[1], "plan_id": spec.plan_id}


def check_synced_plans(console, v):
    state = plan_db_request(console, v, 5, "")  # GET_STATE
    return [p.plan_id for p in state.arg.plans_info]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--announce-base", type=int, required=True)
    ap.add_argument("--vehicles", type=int, required=True)
    ap.add_argument("--service-ports", required=True)
    ap.add_argument("--scenario", choices=["full", "discover", "station", "upload", "synced",
                                           "payloads", "progress", "trust"],
                    default="full")
    ap.add_argument("--plan-id", default="kept")
    ap.add_argument("--hold-s", type=int, default=20)
    args = ap.parse_args()
    first, last = (int(p) for p in args.service_ports.split("-"))
    result = {"ok": False}
    try:
        console = Console(args.announce_base, (first, last))
        console.wait_for("Announce from %d vehicles" % args.vehicles, 40.0,
                         lambda: len(console.vehicles) >= args.vehicles)
        vehicles = sorted(console.vehicles.values(), key=lambda v: v.name)
        result["vehicles"] = {v.name: {"address": v.address, "port": v.target[1]} for v in vehicles}
        addresses = [v.address for v in vehicles]
        if len(set(addresses)) != len(addresses) or not all(0x2000 <= a <= 0x3FFF for a in addresses):
            raise Failure("addresses %r are not distinct values in 0x2000-0x3FFF" % addresses)
        for v in vehicles:
            result["vehicles"][v.name]["connected"] = check_connected(console, v)
        if args.scenario == "full":
            for v in vehicles:
                state = console.wait_for("a position from %s" % v.name, 10.0, lambda: v.received("EstimatedState"))[-1]
                spec, first_goto = two_goto_plan("two-gotos-" + v.name, state.lat, state.lon)
                r = result["vehicles"][v.name]
                r["plan_db"] = check_plan_db(console, v, spec)
                r["mission"] = check_mission(console, v, spec, first_goto)
                r["malformed"] = check_malformed(console, v)
                r["abort"] = check_abort(console, v)
        if args.scenario == "station":
            for v in vehicles:
                result["vehicles"][v.name]["station"] = check_station(console, v, args.hold_s)
        if args.scenario == "upload":
            for v in vehicles:
                state = console.wait_for("a position from %s" % v.name, 10.0, lambda: v.received("EstimatedState"))[-1]
                spec, _ = station_plan(args.plan_id, state.lat, state.lon, 10.0, args.hold_s)
                result["vehicles"][v.name]["plan_db"] = check_plan_db(console, v, spec)
        if args.scenario == "synced":
            for v in vehicles:
                result["vehicles"][v.name]["plan_db"] = check_synced(console, v, args.plan_id)
        if args.scenario == "payloads":
            for v in vehicles:
                result["vehicles"][v.name]["payloads"] = check_payloads(console, v)
        if args.scenario == "progress":
            for v in vehicles:
                result["vehicles"][v.name]["progress"] = check_progress(console, v)
        if args.scenario == "trust":
            stranger = Stranger("127.0.0.2", CONSOLE_ADDRESS + 1)
            console.others.append(stranger)
            for v in vehicles:
                result["vehicles"][v.name]["trust"] = check_trust(console, v, stranger)
        result["console_port"] = console.sock.getsockname()[1]
        result["ignored_announces"] = console.ignored_announces
        result["ok"] = True
    except Failure as e:
        result["error"] = str(e)
    json.dump(result, sys.stdout)
    sys.stdout.write("\n")
    sys.exit(0 if result["ok"] else 1)


if __name__ == "__main__":
    main()

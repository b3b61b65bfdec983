#!/usr/bin/env python3
"""The VE half of the multirate wave transform in Python, standard library only.

It renders the virtual wall for one haptic side at a time over the haptic wire protocol
(docs/wire-protocol.md): the same role as `haptic serve-ve`, for the wall only. Like any VE
it takes what to render from the haptic side: the scheme, T, n and b from the hello, the
wall (surface, K, D) from the configuration sent ahead of it (TOML, read with `tomllib`),
and refuses what it cannot render, naming the key. Start it, then run the haptic half
against it:

    python3 examples/python_ve.py --udp 127.0.0.1:47100
    haptic run --ve-at udp:127.0.0.1:47100 --stiffness 300

A slowly updated VE (20 Hz) in a slow language: the paper's premise. Wave scheme, implicit
integration, no drift compensation; lost u_r are replayed with the mean the running sum
gives, as the Rust VE does.
"""

import argparse
import math
import os
import select
import socket
import struct
import sys
import time
import tomllib
import zlib

VERSION = 6
# body variant indices (docs/wire-protocol.md)
HELLO, WELCOME, REFUSE, UP, DOWN, HEARTBEAT, TELEMETRY, STOP, CONFIG, AXES_HELLO = range(10)
# refusal variants and parameters
R_VERSION, R_BUSY, R_MISMATCH, R_INVALID, R_CONFIG = range(5)
P_SCHEME, P_PERIOD, P_RATIO, P_IMPEDANCE = range(4)
P_POSITION, P_TIMEOUT, P_AXES = 5, 6, 10
WAVE_SCHEME = 0


# --- framing: COBS around postcard bytes and their CRC-32 ------------------------------

def cobs_encode(data):
    out, block = bytearray(), bytearray()
    for byte in data:
        if byte == 0:
            out.append(len(block) + 1)
            out += block
            block = bytearray()
        else:
            block.append(byte)
            if len(block) == 254:
                out.append(255)
                out += block
                block = bytearray()
    out.append(len(block) + 1)
    out += block
    return bytes(out)


def cobs_decode(data):
    out, i = bytearray(), 0
    while i < len(data):
        code = data[i]
        end = i + code
        if code == 0 or end > len(data):
            raise ValueError("bad COBS")
        out += data[i + 1:end]
        i = end
        if code < 255 and i < len(data):
            out.append(0)
    return bytes(out)


def encode_frame(payload):
    raw = payload + struct.pack("<I", zlib.crc32(payload) & 0xFFFFFFFF)
    return cobs_encode(raw) + b"\x00"


def decode_frame(datagram):
    if datagram.endswith(b"\x00"):
        datagram = datagram[:-1]
    raw = cobs_decode(datagram)
    if len(raw) < 4:
        raise ValueError("short frame")
    payload, crc = raw[:-4], struct.unpack("<I", raw[-4:])[0]
    if zlib.crc32(payload) & 0xFFFFFFFF != crc:
        raise ValueError("checksum")
    return payload


# --- postcard: varints, little-endian f64, options, enums -----------------------------

class Reader:
    def __init__(self, data):
        self.data, self.at = data, 0

    def varint(self):
        value, shift = 0, 0
        while True:
            if self.at >= len(self.data) or shift > 63:
                raise ValueError("truncated")
            byte = self.data[self.at]
            self.at += 1
            value |= (byte & 0x7F) << shift
            if byte < 0x80:
                return value
            shift += 7

    def f64(self):
        if self.at + 8 > len(self.data):
            raise ValueError("truncated")
        (value,) = struct.unpack_from("<d", self.data, self.at)
        self.at += 8
        return value

    def option(self, read):
        flag = self.varint()
        return read() if flag == 1 else None

    def bytes(self):
        length = self.varint()
        if self.at + length > len(self.data):
            raise ValueError("truncated")
        self.at += length
        return self.data[self.at - length:self.at]


def varint(value):
    out = bytearray()
    while True:
        byte = value & 0x7F
        value >>= 7
        if value:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return bytes(out)


def f64(value):
    return struct.pack("<d", value)


def option(value, write=f64):
    return b"\x00" if value is None else b"\x01" + write(value)


class Session:
    """One side's frame counter on a connection."""

    def __init__(self, conn):
        self.conn, self.seq, self.last_seen = conn, 0, None

    def frame(self, body_index, body):
        head = varint(VERSION) + varint(self.conn) + varint(self.seq) + varint(body_index)
        self.seq = (self.seq + 1) & 0xFFFFFFFF
        return encode_frame(head + body)


# --- the wave VE around the wall --------------------------------------------------------

class WallVe:
    """Transform II around the wall, solved exactly, implicit (the spring at the step's end)."""

    def __init__(self, b, period_s, stiffness, damping, surface):
        self.b, self.dt = b, period_s
        self.k, self.d, self.surface = stiffness, damping, surface
        self.sqrt_2b = math.sqrt(2.0 * b)

    def start(self, position):
        self.x, self.expected, self.sum, self.emitted = position, 0, 0.0, 0.0

    def contact_force(self, penetration, velocity):
        return max(self.k * penetration + self.d * velocity, 0.0) if penetration > 0 else 0.0

    def response(self, w):
        depth = self.x - self.surface
        free = w / self.b
        if self.contact_force(depth + free * self.dt, free) == 0.0:
            return free, 0.0
        a, c = self.k * depth, self.d + self.k * self.dt
        contact = (w - a) / (self.b + c)
        force = a + c * contact
        if depth + contact * self.dt > 0.0 and force >= 0.0:
            return contact, force
        on_surface = -depth / self.dt
        return on_surface, w - self.b * on_surface

    def advance(self, u_r):
        velocity, force = self.response(self.sqrt_2b * u_r)
        v_r = u_r - 2.0 * force / self.sqrt_2b
        self.x += velocity * self.dt
        return velocity, force, v_r

    def stored(self):
        p = max(self.x - self.surface, 0.0)
        return 0.5 * self.k * p * p

    def step(self, u, seq, total):
        stored_before = self.stored()
        missed = max(seq - self.expected, 0)
        work = 0.0
        if missed > 0:
            mean = (total - u - self.sum) / missed
            for _ in range(min(missed, 100000)):
                velocity, force, dropped = self.advance(mean)
                work += velocity * force * self.dt
                self.emitted += dropped * dropped
        if seq >= self.expected:
            self.expected, self.sum = seq + 1, total
        velocity, force, v_r = self.advance(u)
        work += velocity * force * self.dt
        emitted_before = self.emitted
        self.emitted += v_r * v_r
        report = (f64(self.x) + f64(velocity) + f64(force) + f64(max(self.x - self.surface, 0.0))
                  + option((u, v_r), lambda w: f64(w[0]) + f64(w[1]))
                  + f64(work) + varint(min(missed, 100000)) + f64(self.stored()) + f64(stored_before)
                  + option(None) + f64(0.0) + option(self.surface) + option(None) + option(None))
        return f64(v_r) + f64(emitted_before), report


def refuse(sock, to, nonce, reason):
    body = varint(nonce) + reason
    sock.sendto(Session(0).frame(REFUSE, body), to)


def parse_velocity(r):
    kind = r.varint()
    if kind == 1:
        r.f64()  # low-pass cutoff, Hz
    elif kind == 2:
        r.varint(), r.f64()  # adaptive window: longest window, noise bound
    return kind


def parse_hello(r):
    return {"nonce": r.varint(), "scheme": r.varint(), "period_ns": r.varint(), "n": r.varint(),
            "b": r.f64(), "damping": r.f64(), "tuning": [r.f64() for _ in range(5)],
            "downsample": r.varint(), "velocity": parse_velocity(r),
            "position": r.option(r.f64), "ticks": r.varint(), "timeout_ms": r.varint(),
            "telemetry_every": r.varint(), "velocity_limit": r.f64(), "config_len": r.varint(),
            "config_crc": r.varint()}


def config_refusal(reason):
    text = reason.encode()[:96].decode(errors="ignore").encode()
    return varint(R_CONFIG) + varint(len(text)) + text


def wall_of(hello, text):
    """The wall (surface, K, D) the configuration asks for, or the refusal to answer with."""
    if hello["scheme"] != WAVE_SCHEME:
        return None, varint(R_MISMATCH) + varint(P_SCHEME) + f64(0.0)
    if not (math.isfinite(hello["b"]) and hello["b"] > 0.0):
        return None, varint(R_INVALID) + varint(P_IMPEDANCE)
    if hello["period_ns"] == 0 or hello["n"] == 0:
        return None, varint(R_INVALID) + varint(P_PERIOD if hello["period_ns"] == 0 else P_RATIO)
    try:
        config = tomllib.loads(text.decode())
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        return None, config_refusal(f"unreadable configuration: {e}")
    for key, served in [("ve.kind", "wall"), ("ve_integration", "implicit"), ("drift_compensation", "off")]:
        table, _, name = key.rpartition(".")
        value = (config.get(table, {}) if table else config).get(name)
        if value != served:
            return None, config_refusal(f"{key} = {value!r}: this VE renders {served} only")
    if config.get("faults"):
        return None, config_refusal("faults: this VE injects none")
    wall = config.get("wall", {})
    try:
        surface, k, d = (float(wall[key]) for key in ("surface_rad", "stiffness_nm_per_rad", "damping_nms_per_rad"))
    except (KeyError, TypeError, ValueError) as e:
        return None, config_refusal(f"wall: {e} missing or not a number")
    for key, value in [("wall.stiffness_nm_per_rad", k), ("wall.damping_nms_per_rad", d)]:
        if not (math.isfinite(value) and value >= 0.0):
            return None, config_refusal(f"{key} = {value}: must be finite and >= 0")
    # last: a probe (no position) learns every other refusal first
    if hello["position"] is None or not math.isfinite(hello["position"]):
        return None, varint(R_INVALID) + varint(P_POSITION)
    if hello["timeout_ms"] == 0:
        return None, varint(R_INVALID) + varint(P_TIMEOUT)
    return (surface, k, d), None


def assembled(chunks, hello):
    """The configuration `hello` names, once every chunk of it has arrived; else None."""
    if hello["config_len"] == 0:
        return b""
    parts = chunks.get(hello["nonce"], {})
    data = b"".join(parts[offset] for offset in sorted(parts))
    if len(data) != hello["config_len"] or zlib.crc32(data) & 0xFFFFFFFF != hello["config_crc"]:
        return None
    return data


def serve(args):
    host, port = args.udp.rsplit(":", 1)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((host, int(port)))
    print(f"python VE serving the wall on udp:{host}:{sock.getsockname()[1]}", file=sys.stderr, flush=True)
    peer, ve, session, heard, timeout, updates, welcome = None, None, None, 0.0, 0.0, 0, None
    chunks = {}  # the configuration chunks that came ahead of a hello, by its nonce
    while True:
        ready, _, _ = select.select([sock], [], [], 0.05)
        if peer is not None and time.monotonic() - heard > timeout:
            print(f"connection {session.conn} from {peer[0]}:{peer[1]}: {updates} VE updates; "
                  "the haptic side fell silent (timeout)", file=sys.stderr, flush=True)
            peer = None
            if args.once:
                return 1
        if not ready:
            continue
        datagram, sender = sock.recvfrom(2048)
        try:
            r = Reader(decode_frame(datagram))
            version = r.varint()
            if version != VERSION:
                refuse(sock, sender, 0, varint(R_VERSION) + varint(VERSION))
                continue
            frame_conn, seq, body = r.varint(), r.varint(), r.varint()
            if body == CONFIG and peer is None:
                nonce, offset, _total = r.varint(), r.varint(), r.varint()
                if len(chunks) > 16:
                    chunks.clear()  # stale hellos' chunks
                chunks.setdefault(nonce, {})[offset] = r.bytes()
                continue
            if body == AXES_HELLO:
                # a multi-axis hello (its nonce first): this VE renders one axis
                refuse(sock, sender, r.varint(), varint(R_MISMATCH) + varint(P_AXES) + f64(1.0))
                continue
            if body == HELLO:
                hello = parse_hello(r)
                if peer is not None and sender != peer:
                    refuse(sock, sender, hello["nonce"], varint(R_BUSY))
                elif peer is not None:
                    sock.sendto(session.frame(WELCOME, welcome), peer)  # a repeated hello
                elif (text := assembled(chunks, hello)) is None:
                    continue  # a chunk is missing: the hello comes again, with its chunks
                elif (wall := wall_of(hello, text))[1] is not None:
                    if hello["position"] is not None or wall[1][0] != R_INVALID:  # a probe's yes
                        print(f"refused a hello from {sender[0]}:{sender[1]}", file=sys.stderr, flush=True)
                    refuse(sock, sender, hello["nonce"], wall[1])
                else:
                    conn = int.from_bytes(os.urandom(4), "little") or 1  # random: unguessable
                    peer, session, updates = sender, Session(conn), 0
                    chunks.clear()
                    period_ve = hello["period_ns"] * 1e-9 * hello["n"]
                    ve = WallVe(hello["b"], period_ve, wall[0][1], wall[0][2], wall[0][0])
                    ve.start(hello["position"])
                    timeout, heard = hello["timeout_ms"] * 1e-3, time.monotonic()
                    welcome = varint(hello["nonce"]) + f64(hello["position"]) + varint(0) + f64(0.0)
                    sock.sendto(session.frame(WELCOME, welcome), peer)
                continue
            if sender != peer or frame_conn != session.conn:
                continue  # another address or connection: dropped
            if session.last_seen is not None and ((seq - session.last_seen) & 0xFFFFFFFF) >= 0x80000000 \
                    or seq == session.last_seen:
                continue  # not newer: reordered or duplicated
            if ((seq - (session.last_seen if session.last_seen is not None else 0xFFFFFFFF)) & 0xFFFFFFFF) > 4096:
                continue  # beyond the window: a violation, not a new high-water mark
            session.last_seen = seq
            heard = time.monotonic()
            if body == UP:
                _tick, sent_ns, message = r.varint(), r.varint(), r.varint()
                if message != 0:
                    continue
                u, useq, total, _position = r.f64(), r.varint(), r.f64(), r.f64()
                down, report = ve.step(u, useq, total)
                updates += 1
                sock.sendto(session.frame(DOWN, varint(sent_ns) + varint(0) + down + report), peer)
            elif body == STOP:
                print(f"connection {session.conn} from {peer[0]}:{peer[1]}: {updates} VE updates; "
                      "the haptic side stopped", file=sys.stderr, flush=True)
                peer = None
                if args.once:
                    return 0
        except (ValueError, IndexError, struct.error):
            continue  # not a frame of this protocol: dropped


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--udp", required=True, metavar="ADDR", help="address to serve on, IP:PORT")
    parser.add_argument("--once", action="store_true", help="serve one connection, then exit")
    try:
        return serve(parser.parse_args())
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())

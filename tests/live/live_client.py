"""A minimal Foxglove WebSocket client for the tests (the ``websockets`` library, on
loopback), and a protobuf decoder driven by the schemas the server advertises (no
protobuf library: the wire format read field by field, the field names taken from the
advertised ``FileDescriptorSet``).

Protocol (foxglove ws-protocol spec, subprotocol ``foxglove.sdk.v1``, the one
foxglove-sdk 0.30 accepts): the server sends ``serverInfo`` and ``advertise`` as JSON
text; the client sends ``subscribe``; the server sends binary *Message Data* frames
(opcode 0x01, uint32 subscription id, uint64 log time [ns], payload) and *Time* frames
(opcode 0x02, uint64 [ns]).
"""

from __future__ import annotations

import asyncio
import base64
import json
import struct
import time
from dataclasses import dataclass, field
from typing import Any

import websockets

SUBPROTOCOL = "foxglove.sdk.v1"


@dataclass
class Received:
    server_info: dict[str, Any] = field(default_factory=dict)
    channels: dict[str, dict[str, Any]] = field(default_factory=dict)   # topic -> advertised channel
    messages: dict[str, list[tuple[int, bytes]]] = field(default_factory=dict)  # topic -> [(log_time, payload)]
    times: list[int] = field(default_factory=list)

    def count(self, topic: str) -> int:
        return len(self.messages.get(topic, []))


async def _session(url: str, *, topics: set[str], until_topic: str, until_count: int | None, idle_s: float,
                   connect_timeout_s: float) -> Received:
    deadline = time.monotonic() + connect_timeout_s
    while True:  # the server may still be starting (the CLI runs its simulation first)
        try:
            ws = await websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None)
            break
        except OSError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.1)
    out = Received()
    by_sub: dict[int, str] = {}
    async with ws:
        assert ws.subprotocol == SUBPROTOCOL
        while not topics <= set(out.channels):
            msg = json.loads(await asyncio.wait_for(ws.recv(), 10.0))
            if msg["op"] == "serverInfo":
                out.server_info = msg
            elif msg["op"] == "advertise":
                out.channels.update({c["topic"]: c for c in msg["channels"]})
        subs = [{"id": i + 1, "channelId": out.channels[t]["id"]} for i, t in enumerate(sorted(topics))]
        by_sub = {s["id"]: t for s, t in zip(subs, sorted(topics), strict=True)}
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
        while until_count is None or out.count(until_topic) < until_count:
            try:
                frame = await asyncio.wait_for(ws.recv(), idle_s)
            except TimeoutError:
                break
            if isinstance(frame, str):
                continue
            if frame[0] == 1:
                sub, log_time = struct.unpack_from("<IQ", frame, 1)
                out.messages.setdefault(by_sub[sub], []).append((log_time, bytes(frame[13:])))
            elif frame[0] == 2:
                out.times.append(struct.unpack_from("<Q", frame, 1)[0])
    return out


def receive(url: str, topics: set[str], *, until_topic: str, until_count: int | None = None, idle_s: float = 2.0,
            connect_timeout_s: float = 10.0) -> Received:
    """Connect, wait for ``topics`` to be advertised, subscribe to them and collect the
    messages until ``until_count`` of ``until_topic`` arrived or nothing came for
    ``idle_s`` seconds."""
    return asyncio.run(_session(url, topics=topics, until_topic=until_topic, until_count=until_count,
                                idle_s=idle_s, connect_timeout_s=connect_timeout_s))


# ---------------------------------------------------------------------- protobuf wire format
def _varint(data: bytes, i: int) -> tuple[int, int]:
    shift = value = 0
    while True:
        b = data[i]
        i += 1
        value |= (b & 0x7F) << shift
        if not b & 0x80:
            return value, i
        shift += 7


def wire_fields(data: bytes) -> list[tuple[int, int, Any]]:
    """``(field number, wire type, raw value)`` of every field of a protobuf message."""
    out, i = [], 0
    while i < len(data):
        key, i = _varint(data, i)
        number, wire = key >> 3, key & 7
        if wire == 0:
            value, i = _varint(data, i)
        elif wire == 1:
            value, i = data[i:i + 8], i + 8
        elif wire == 2:
            n, i = _varint(data, i)
            value, i = data[i:i + n], i + n
        elif wire == 5:
            value, i = data[i:i + 4], i + 4
        else:
            raise ValueError(f"unsupported wire type {wire}")
        out.append((number, wire, value))
    return out


# FieldDescriptorProto types
_DOUBLE, _FLOAT, _STRING, _MESSAGE, _BYTES, _BOOL = 1, 2, 9, 11, 12, 8
_FIXED = {1: "<d", 2: "<f", 6: "<Q", 7: "<I", 15: "<i", 16: "<q"}


class Descriptors:
    """Message layouts read from a base64 ``FileDescriptorSet`` (an advertised schema)."""

    def __init__(self, schema_b64: str) -> None:
        self.messages: dict[str, dict[int, tuple[str, int, str, bool]]] = {}
        for n, _, file in wire_fields(base64.b64decode(schema_b64)):
            if n != 1:
                continue
            fields = wire_fields(file)
            package = next((v.decode() for k, _, v in fields if k == 2), "")
            for k, _, message in fields:
                if k == 4:
                    self._message(message, package)

    def _message(self, data: bytes, prefix: str) -> None:
        fields = wire_fields(data)
        name = next(v.decode() for k, _, v in fields if k == 1)
        full = f"{prefix}.{name}" if prefix else name
        layout = {}
        for k, _, f in fields:
            if k == 2:
                ff = {n: v for n, _, v in wire_fields(f)}
                layout[ff[3]] = (ff[1].decode(), ff.get(5, 0), ff.get(6, b"").decode().lstrip("."), ff.get(4) == 3)
            elif k == 3:
                self._message(f, full)
        self.messages[full] = layout

    def decode(self, data: bytes, message: str) -> dict[str, Any]:
        """The message as a dict (repeated fields as lists, unset fields absent)."""
        layout = self.messages[message]
        out: dict[str, Any] = {}
        for number, wire, raw in wire_fields(data):
            if number not in layout:
                continue
            name, ftype, type_name, repeated = layout[number]
            if ftype == _MESSAGE:
                values = [self.decode(raw, type_name)]
            elif ftype == _STRING:
                values = [raw.decode()]
            elif ftype == _BYTES:
                values = [raw]
            elif wire == 2:  # packed scalars
                fmt = _FIXED.get(ftype)
                if fmt is None:
                    values, i = [], 0
                    while i < len(raw):
                        v, i = _varint(raw, i)
                        values.append(v)
                else:
                    size = struct.calcsize(fmt)
                    values = [struct.unpack_from(fmt, raw, j)[0] for j in range(0, len(raw), size)]
            elif ftype in _FIXED:
                values = [struct.unpack(_FIXED[ftype], raw)[0]]
            else:
                values = [bool(raw) if ftype == _BOOL else raw]
            if repeated:
                out.setdefault(name, []).extend(values)
            else:
                out[name] = values[-1]
        return out

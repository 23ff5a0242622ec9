"""A minimal Foxglove WebSocket protocol client for the tests (``websockets`` package).

It speaks the protocol as the Foxglove app does: offers both subprotocol names, reads the
JSON ``serverInfo``/``advertise`` ops, subscribes by channel id and decodes binary
``messageData`` frames (opcode 1: subscription id u32, log time u64, payload)."""

from __future__ import annotations

import asyncio
import json
import struct
import time

import websockets

SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]


async def connect(url: str, deadline_s: float = 120.0):
    """Connect, retrying while the server is not up yet (bounded by ``deadline_s``)."""
    t_end = time.monotonic() + deadline_s
    while True:
        try:
            return await websockets.connect(
                url, subprotocols=SUBPROTOCOLS, max_size=2**26, close_timeout=1
            )
        except (OSError, websockets.InvalidHandshake):
            if time.monotonic() > t_end:
                raise
            await asyncio.sleep(0.2)


async def receive(
    url: str, wanted: dict[str, int], deadline_s: float = 120.0
) -> tuple[dict, dict[str, list[tuple[int, bytes]]]]:
    """Subscribe to the ``wanted`` topics and collect up to that many messages of each.

    Returns (advertised channels by topic, [(log_time, payload), ...] by topic); stops when
    every wanted topic has its count or at ``deadline_s``."""
    ws = await connect(url, deadline_s)
    channels: dict[str, dict] = {}
    got: dict[str, list[tuple[int, bytes]]] = {t: [] for t in wanted}
    sub_topic: dict[int, str] = {}
    t_end = time.monotonic() + deadline_s
    try:
        while time.monotonic() < t_end:
            if all(len(got[t]) >= n for t, n in wanted.items()):
                break
            try:
                frame = await asyncio.wait_for(
                    ws.recv(), timeout=max(0.1, t_end - time.monotonic())
                )
            except (TimeoutError, websockets.ConnectionClosed):
                break
            if isinstance(frame, str):
                op = json.loads(frame)
                if op.get("op") == "advertise":
                    subs = []
                    for ch in op["channels"]:
                        channels[ch["topic"]] = ch
                        if ch["topic"] in wanted and ch["id"] not in sub_topic.values():
                            sid = len(sub_topic) + 1
                            sub_topic[sid] = ch["topic"]
                            subs.append({"id": sid, "channelId": ch["id"]})
                    if subs:
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                continue
            if frame[0] == 1:
                sid, log_time = struct.unpack_from("<IQ", frame, 1)
                topic = sub_topic.get(sid)
                if topic is not None and len(got[topic]) < wanted[topic]:
                    got[topic].append((log_time, bytes(frame[13:])))
    finally:
        await ws.close()
    return channels, got

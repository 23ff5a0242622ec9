"""Live view in Foxglove: the recording's topics served on a Foxglove WebSocket server.

The server is ``foxglove-sdk``'s (``foxglove.start_server``); what it publishes is exactly what
the MCAP recorder writes (the message table's topics), because the recorder itself produces
it: :class:`FoxgloveWriter` stands in for ``mcap.writer.Writer`` under
:class:`~runtime.recording.mcap_writer.McapRecorder` (same ``ros2msg`` schema texts, same
``cdr`` bytes, same topics, ``log_time`` on the same run clock).  Attachments and metadata have
no place in the live protocol and are dropped.

Latched topics (``/tf_static``, ``/map``, ``/markers``, ``/route``: ROS 2 transient-local) are
written once when the run starts, before any viewer connects; the server re-sends the last
message of each to every new subscriber, which is what a late ROS 2 subscriber to a
transient-local topic gets.

Clients: the Foxglove app (Open connection → Foxglove WebSocket → ``ws://HOST:PORT``), or any
client of the Foxglove WebSocket protocol.  The SDK names the protocol ``foxglove.sdk.v1``
(the same messages as the older ``foxglove.websocket.v1``); clients that offer only the old
name are refused by the SDK's handshake.
"""

from __future__ import annotations

import logging
import threading
import time

from runtime.recording import message_table

log = logging.getLogger(__name__)
DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
SUBPROTOCOL = "foxglove.sdk.v1"


class FoxgloveWriter:
    """The subset of ``mcap.writer.Writer`` the recorder calls, publishing live instead.

    One ``foxglove.Context`` per writer, so two servers in one process (tests) never share
    channels.  ``port=0`` picks a free port; :attr:`port` says which.
    """

    def __init__(
        self,
        host: str = DEFAULT_HOST,
        port: int = DEFAULT_PORT,
        name: str = "rctag-robot",
        message_backlog_size: int | None = None,
        start: bool = True,
    ) -> None:
        import foxglove
        from foxglove.websocket import ServerListener

        self._foxglove = foxglove
        self._ctx = foxglove.Context()
        self._schemas: dict[int, tuple[str, str, bytes]] = {}
        self._channels: dict[int, object] = {}
        self._topics: dict[int, str] = {}
        self._latched: dict[str, tuple[bytes, int]] = {}  # topic -> (last message, log_time)
        self._lock = threading.Lock()
        self.published = 0
        writer = self

        class _Listener(ServerListener):
            def on_subscribe(self, client, channel) -> None:
                # the server may call this before the new subscription takes messages: re-send
                # a little later, twice (a static message twice is harmless), off its thread
                threading.Thread(
                    target=writer._resend_latched_later, args=(channel.topic,), daemon=True
                ).start()

        self._server = None
        self.host = host
        self.port = int(port)
        self._server_args = dict(
            name=name,
            host=host,
            port=int(port),
            context=self._ctx,
            server_listener=_Listener(),
            message_backlog_size=message_backlog_size,
        )
        if start:
            self.start_server()

    def start_server(self) -> None:
        """Start listening.  Channels created before this are advertised to every client in
        its first ``advertise``; one created while a client is connecting can be advertised to
        it yet unknown to its subscription (seen on a busy machine), so the live recorder
        declares its topics first."""
        if self._server is None:
            self._server = self._foxglove.start_server(**self._server_args)
            self.port = int(self._server.port)

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    # --- mcap.writer.Writer's interface -------------------------------------------------------
    def start(self, profile: str = "", library: str = "") -> None:
        pass

    def add_metadata(self, name: str, data: dict) -> None:
        pass

    def add_attachment(self, *args, **kwargs) -> None:
        pass

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        sid = len(self._schemas) + 1
        self._schemas[sid] = (name, encoding, bytes(data))
        return sid

    def register_channel(
        self, topic: str, message_encoding: str, schema_id: int, metadata: dict | None = None
    ) -> int:
        name, encoding, data = self._schemas[schema_id]
        schema = self._foxglove.Schema(name=name, encoding=encoding, data=data)
        ch = self._foxglove.Channel(
            topic,
            schema=schema,
            message_encoding=message_encoding,
            context=self._ctx,
            metadata={str(k): str(v) for k, v in (metadata or {}).items()},
        )
        cid = len(self._channels) + 1
        self._channels[cid] = ch
        self._topics[cid] = topic
        return cid

    def add_message(
        self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0
    ) -> None:
        topic = self._topics[channel_id]
        if topic in message_table.LATCHED:
            with self._lock:
                self._latched[topic] = (bytes(data), int(log_time))
        self._channels[channel_id].log(bytes(data), log_time=int(log_time))
        self.published += 1

    def flush(self) -> None:
        pass

    def finish(self) -> None:
        self.stop()

    # --- the server ---------------------------------------------------------------------------
    def _resend_latched_later(self, topic: str, delays: tuple[float, ...] = (0.05, 0.5)) -> None:
        for d in delays:
            time.sleep(d)
            if self._server is None:
                return
            self._resend_latched(topic)

    def _resend_latched(self, topic: str) -> None:
        with self._lock:
            last = self._latched.get(topic)
        if last is None:
            return
        for cid, t in self._topics.items():
            if t == topic:
                # to every subscriber of the channel: the others get the same static message
                # again, which a viewer treats like a re-latched one
                self._channels[cid].log(last[0], log_time=last[1])

    def stop(self) -> None:
        server, self._server = getattr(self, "_server", None), None
        if server is not None:
            server.stop()


def check_live_address(host: str, port_text: str) -> tuple[str, int]:
    """``--foxglove [PORT]`` / ``--foxglove-host``: a port number that is free on ``host``.

    Checked before the run starts (a busy port is one line, exit 2, before anything moves)."""
    import importlib.util
    import socket

    from plumbing.errors import InputError

    if importlib.util.find_spec("foxglove") is None:
        raise InputError(
            "<arg>", "needs foxglove-sdk: pip install 'rctag-robot[live]'", "--foxglove"
        )
    try:
        port = int(port_text)
    except ValueError:
        raise InputError(
            "<arg>", f"expected a port number, got {port_text!r}", "--foxglove"
        ) from None
    if not 1 <= port <= 65535:
        raise InputError("<arg>", f"port must be 1..65535, got {port}", "--foxglove")
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except (OSError, UnicodeError) as err:
        raise InputError("<arg>", f"cannot resolve {host!r} ({err})", "--foxglove-host") from None
    family, _, _, _, addr = infos[0]
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(addr)
        except OSError as err:
            raise InputError(
                "<arg>", f"cannot listen on {host}:{port}: {err.strerror}", "--foxglove"
            ) from None
    return host, port


def make_live_recorder(host: str, port: int, site, placement, rig, metadata=None, **kw):
    """A :class:`McapRecorder` whose output is a live Foxglove server instead of a file."""
    from runtime.recording.mcap_writer import McapRecorder

    writer = FoxgloveWriter(host, port, start=False)
    rec = McapRecorder(
        writer.url,
        site,
        placement,
        rig,
        metadata=metadata,
        writer=writer,
        # live viewers want particles and trajectories often; nothing is stored
        particles_period_s=kw.pop("particles_period_s", 0.5),
        trajectory_period_s=kw.pop("trajectory_period_s", 2.0),
        **kw,
    )
    for topic, name in message_table.run_topics(rec.cameras):
        rec.declare(topic, name)  # declared before the server starts (see start_server)
    writer.start_server()
    return rec


__all__ = [
    "DEFAULT_HOST",
    "DEFAULT_PORT",
    "SUBPROTOCOL",
    "FoxgloveWriter",
    "check_live_address",
    "make_live_recorder",
]

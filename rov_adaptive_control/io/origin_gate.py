"""A WebSocket front that lets in only local pages and read-only requests, relaying to a
WebSocket server on a private loopback port (the Foxglove bridge's SDK server).

A browser lets any web page open a WebSocket to 127.0.0.1, and tells the server which page
in the Origin header; the foxglove-sdk server has no hook to look at it. OriginGate listens
on the public port instead and refuses the handshake (HTTP 403) unless Origin is a local
one (http(s)://localhost, 127.0.0.1 or [::1], any port) or absent (a client that is not a
browser: it is a local process, already able to read DDS). Once in, a client may only
subscribe and unsubscribe: every other request (client publish, service calls, parameter
or connection-graph requests) and every binary client message is dropped and counted, so
the bridge stays read-only whatever the server behind it would accept. There is no
authentication: anyone on this machine can read the topics served.

A subscription the server refuses for a channel it has just advertised to the session is
sent again (after RESUBSCRIBE_DELAY_S, doubling, at most SUBSCRIBE_RETRIES times per
channel), and that refusal is not relayed:
foxglove-sdk (0.30) queues a channel's advertise to a client before it enters the channel
in that client's table, so a client that answers the advertise at once can meet "Unknown
channel ID" when the server's thread was descheduled in between (seen beside a loaded
machine: the subscription lost, the client never got a message of the channel).
"""
import asyncio
import json
import re
import threading

from websockets.asyncio.client import connect
from websockets.asyncio.server import serve
from websockets.exceptions import ConnectionClosed

# Origins of pages served from this machine (scheme, loopback host, optional port).
LOCAL_ORIGIN = re.compile(r"(https?)://(localhost|127\.0\.0\.1|\[::1\])(:\d{1,5})?")
# The Foxglove WebSocket subprotocols (foxglove-sdk 0.30: the first; older clients: the
# second).
SUBPROTOCOLS = ("foxglove.sdk.v1", "foxglove.websocket.v1")
# Client requests let through: reading only.
READ_ONLY_OPS = ("subscribe", "unsubscribe")
# The server's refusal of a subscription (a status message) for a channel it does not know.
UNKNOWN_CHANNEL = re.compile(r"Unknown channel ID: (\d+)")
# Such a subscription is sent again after RESUBSCRIBE_DELAY_S, then twice as long, at most
# SUBSCRIBE_RETRIES times per channel (the server's thread is descheduled for that long).
SUBSCRIBE_RETRIES = 5
RESUBSCRIBE_DELAY_S = 0.05


def client_request_allowed(frame) -> bool:
    """Whether a client's frame is a read-only request (a JSON text with an op in
    READ_ONLY_OPS); binary frames (client message data, service calls) never are."""
    if not isinstance(frame, str):
        return False
    try:
        op = json.loads(frame).get("op")
    except (ValueError, AttributeError):
        return False
    return op in READ_ONLY_OPS


class OriginGate:
    """The front on host:port (port 0: any free one, see .port) before the server at
    ws://127.0.0.1:upstream_port; it runs its own asyncio loop in a daemon thread.

    counters : refused_origins (handshakes refused), dropped_requests (client frames not
    relayed), clients (sessions relayed), clients_connected (sessions open now),
    resubscribed (subscriptions sent again after an advertise-subscribe race).
    """

    def __init__(self, host: str, port: int, upstream_port: int):
        self.host, self.upstream_port = host, upstream_port
        self.counters = {"refused_origins": 0, "dropped_requests": 0, "clients": 0,
                         "clients_connected": 0, "resubscribed": 0}
        self._loop = asyncio.new_event_loop()
        self._stopped = None
        ready = threading.Event()
        self._failure = None
        self.port = None
        self._thread = threading.Thread(target=self._run, args=(port, ready), daemon=True)
        self._thread.start()
        ready.wait()
        if self._failure is not None:
            raise self._failure

    def _run(self, port: int, ready: threading.Event) -> None:
        asyncio.set_event_loop(self._loop)
        self._loop.run_until_complete(self._serve(port, ready))

    async def _serve(self, port: int, ready: threading.Event) -> None:
        self._stopped = asyncio.Event()
        try:
            server = await serve(self._session, self.host, port, origins=[LOCAL_ORIGIN, None],
                                 subprotocols=list(SUBPROTOCOLS),
                                 process_request=self._count_refusal, max_size=None)
        except OSError as exc:
            self._failure = exc
            ready.set()
            return
        self.port = server.sockets[0].getsockname()[1]
        ready.set()
        async with server:
            await self._stopped.wait()

    def _count_refusal(self, connection, request):
        origin = request.headers.get("Origin")
        if origin is not None and LOCAL_ORIGIN.fullmatch(origin) is None:
            self.counters["refused_origins"] += 1
        return None                     # the handshake's own origins check refuses it

    async def _session(self, client) -> None:
        self.counters["clients"] += 1
        self.counters["clients_connected"] += 1
        session = _Subscriptions()
        try:
            async with connect(f"ws://127.0.0.1:{self.upstream_port}",
                               subprotocols=[client.subprotocol or SUBPROTOCOLS[0]],
                               max_size=None) as upstream:
                await asyncio.gather(self._to_upstream(client, upstream, session),
                                     self._to_client(upstream, client, session))
        except (ConnectionClosed, OSError):
            pass
        finally:
            self.counters["clients_connected"] -= 1

    async def _to_upstream(self, client, upstream, session) -> None:
        try:
            async for frame in client:
                if client_request_allowed(frame):
                    session.on_request(json.loads(frame))
                    await upstream.send(frame)
                else:
                    self.counters["dropped_requests"] += 1
        finally:
            await upstream.close()

    async def _to_client(self, upstream, client, session) -> None:
        try:
            async for frame in upstream:
                again = session.on_server_text(frame) if isinstance(frame, str) else None
                if again is not None:
                    entry, retry = again
                    self.counters["resubscribed"] += 1
                    task = asyncio.create_task(self._subscribe_again(
                        upstream, entry, RESUBSCRIBE_DELAY_S * 2 ** (retry - 1)))
                    session.tasks.add(task)
                    task.add_done_callback(session.tasks.discard)
                    continue
                await client.send(frame)
        finally:
            await client.close()

    @staticmethod
    async def _subscribe_again(upstream, entry: dict, delay_s: float) -> None:
        await asyncio.sleep(delay_s)
        try:
            await upstream.send(json.dumps({"op": "subscribe", "subscriptions": [entry]}))
        except ConnectionClosed:
            pass

    def stop(self) -> None:
        """Close the front and its sessions; returns when its thread has ended."""
        if self._stopped is not None and self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._stopped.set)
        self._thread.join(timeout=10.0)


class _Subscriptions:
    """One session's channels advertised by the server and subscriptions asked for by the
    client, to send again a subscription the server refused in its advertise race."""

    def __init__(self):
        self.advertised = set()         # channel ids
        self.asked = {}                 # channel id -> the client's subscription entry
        self.retries = {}               # channel id -> subscriptions sent again
        self.tasks = set()              # the pending sends of those

    def on_request(self, request: dict) -> None:
        """A client request relayed (subscribe / unsubscribe); what it cannot read, the
        server answers (nothing is kept for it here)."""
        if request.get("op") == "subscribe":
            for entry in _entries(request, "subscriptions", dict):
                if type(entry.get("channelId")) is int:
                    self.asked[entry["channelId"]] = entry
        elif request.get("op") == "unsubscribe":
            gone = set(_entries(request, "subscriptionIds", int))
            self.asked = {c: e for c, e in self.asked.items() if e.get("id") not in gone}

    def on_server_text(self, frame: str):
        """(the subscription entry to send again, its retry number 1, 2...) when frame
        refuses one in the advertise race, else None (frame goes to the client)."""
        try:
            msg = json.loads(frame)
        except ValueError:
            return None
        op = msg.get("op") if isinstance(msg, dict) else None
        if op == "advertise":
            self.advertised.update(c["id"] for c in _entries(msg, "channels", dict)
                                   if type(c.get("id")) is int)
        elif op == "unadvertise":
            self.advertised.difference_update(_entries(msg, "channelIds", int))
        elif op == "status":
            unknown = UNKNOWN_CHANNEL.fullmatch(str(msg.get("message", "")))
            channel = int(unknown.group(1)) if unknown else None
            if channel in self.advertised and channel in self.asked \
                    and self.retries.get(channel, 0) < SUBSCRIBE_RETRIES:
                self.retries[channel] = self.retries.get(channel, 0) + 1
                return self.asked[channel], self.retries[channel]
        return None


def _entries(msg: dict, key: str, kind) -> list:
    """The items of type kind (int or dict; not bool) of the list msg[key]; [] when it is
    not a list."""
    items = msg.get(key)
    if not isinstance(items, list):
        return []
    return [i for i in items if type(i) is kind]

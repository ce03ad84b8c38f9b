"""The messages between the tablet page and the server (JSON over the WebSocket ``/ws``,
or one at a time with ``POST /api/command``).

From the page (validated here: a discriminated union on ``type``, no extra keys):

* ``{"type": "plan", "place": NAME}``: plan a path from the walker's pose to a place,
  without moving (answered with ``plan``);
* ``{"type": "go", "place": NAME}``: plan and start the guidance there (stops the
  current one first); answered with ``ack``, and every page gets ``path`` and
  ``announce``;
* ``{"type": "stop"}``: release the walker at once (``ack``, and ``announce`` to all);
* ``{"type": "ping", "id": N}``: answered with ``pong`` (same ``id``, server time).

From the server: ``hello`` (on connection: the map, the state, the current path),
``state`` (at most ``update_rate_hz`` per page: pose, speed, authority, brake,
bracelet, motors, distance left, ``wall_time`` of the tick it shows), ``path``,
``event`` (``kind``: ``brake``, ``bracelet``, ``motor``, ``authority``; ``text`` in
plain words), ``announce`` (``text``, ``level``: ``info``, ``success``, ``error``: the
page reads it aloud in an aria-live region), ``plan``, ``ack``, ``pong``, and
``error`` (``message``: a malformed message; the connection stays open).
"""

from __future__ import annotations

import json
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

#: Longest message accepted from a page [bytes, UTF-8 for a text frame] (the longest
#: valid one is far shorter).
MAX_MESSAGE_BYTES = 4096

PlaceName = Annotated[str, Field(min_length=1, max_length=100)]


class _Message(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class PlanRequest(_Message):
    type: Literal["plan"]
    place: PlaceName


class GoRequest(_Message):
    type: Literal["go"]
    place: PlaceName


class StopRequest(_Message):
    type: Literal["stop"]


class PingRequest(_Message):
    type: Literal["ping"]
    id: int = Field(0, ge=0, le=2**53)


ClientMessage = Annotated[PlanRequest | GoRequest | StopRequest | PingRequest, Field(discriminator="type")]

_ADAPTER: TypeAdapter[Any] = TypeAdapter(ClientMessage)


class MessageError(ValueError):
    """A malformed message from a page: :attr:`message` says what was expected."""


def parse_message(raw: str | bytes) -> PlanRequest | GoRequest | StopRequest | PingRequest:
    """Validate one message from a page (:class:`MessageError` saying what is wrong)."""
    # bytes, also for a text frame (its UTF-8); a string longer in characters is longer in bytes
    exact = isinstance(raw, bytes) or len(raw) <= MAX_MESSAGE_BYTES
    size = len(raw) if isinstance(raw, bytes) or not exact else len(raw.encode("utf-8", "surrogatepass"))
    if size > MAX_MESSAGE_BYTES:
        raise MessageError(f"message of {'' if exact else 'at least '}{size} bytes: expected at most "
                           f"{MAX_MESSAGE_BYTES}")
    try:
        data = json.loads(raw)
    except (ValueError, RecursionError) as exc:
        raise MessageError(f"expected a JSON object, got invalid JSON ({str(exc)[:80]})") from None
    if not isinstance(data, dict):
        raise MessageError(f"expected a JSON object with a 'type', got {type(data).__name__}")
    try:
        return _ADAPTER.validate_python(data)
    except ValidationError as exc:
        raise MessageError(describe(exc)) from None


def describe(exc: ValidationError) -> str:
    """The validation errors in one line: ``key: what was expected; ...``."""
    parts = []
    for err in exc.errors(include_url=False, include_input=False)[:5]:
        loc = ".".join(str(p) for p in err["loc"])
        msg = err["msg"]
        if err["type"] == "union_tag_invalid" or err["type"] == "union_tag_not_found":
            loc, msg = "type", "expected one of 'plan', 'go', 'stop', 'ping'"
        elif err["type"] == "extra_forbidden":
            msg = "unknown key"
        parts.append(f"{loc}: {msg}" if loc else msg)
    return "; ".join(parts)


def error_message(message: str) -> dict[str, Any]:
    """The ``error`` answer to a malformed message."""
    return {"type": "error", "message": message}

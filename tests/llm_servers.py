"""Loopback model servers for the adapter tests: real HTTP on 127.0.0.1, an ephemeral port, and the
real wire format of each provider (checked against the official clients in test_llm_wire.py).

- FakeServer(wire="openai"|"ollama", replies=[...]): serves scripted replies in order, the last
  one forever, and records every request. A reply is an Answer, a Status (an error answer in the
  provider's own error shape), or a Hang (no answer at all until the server stops).
"""

from __future__ import annotations

import json
import os
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any, Literal

__all__ = [
    "GOOD_L",
    "RATE_LIMITED",
    "SERVER_ERROR",
    "Answer",
    "FakeServer",
    "Hang",
    "Request",
    "Status",
    "fast_settings",
    "ollama_error",
    "openai_error",
]


@dataclass(frozen=True)
class Answer:
    content: str | None = None
    refusal: str | None = None  # OpenAI: content null, message.refusal set
    tool_arguments: str | None = None  # OpenAI: answer as a tool call with these arguments
    finish_reason: str = "stop"


@dataclass(frozen=True)
class Status:
    code: int
    body: Any
    headers: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Hang:
    seconds: float = 30.0


@dataclass(frozen=True)
class Request:
    method: str
    path: str
    headers: dict[str, str]
    body: Any


def openai_error(code: int, message: str, type_: str, err_code: str | None = None, param: str | None = None) -> Status:
    """An error in OpenAI's shape: {"error": {"message", "type", "param", "code"}}."""
    return Status(code, {"error": {"message": message, "type": type_, "param": param, "code": err_code}})


def ollama_error(code: int, message: str) -> Status:
    """An error in Ollama's shape: {"error": "..."}."""
    return Status(code, {"error": message})


RATE_LIMITED = {
    "openai": openai_error(429, "Rate limit reached for requests", "requests", "rate_limit_exceeded"),
    "ollama": ollama_error(429, "too many requests"),
}
SERVER_ERROR = {
    "openai": openai_error(500, "The server had an error while processing your request. Sorry about that!", "server_error"),
    "ollama": ollama_error(500, "llama runner process has terminated: exit status 2"),
}


class FakeServer:
    def __init__(self, wire: Literal["openai", "ollama"], replies: list[Answer | Status | Hang],
                 *, reject: Callable[[dict], Status | None] | None = None):
        self.wire = wire
        self.replies = list(replies)
        self.reject = reject
        self.requests: list[Request] = []
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._served = 0
        self._httpd: ThreadingHTTPServer | None = None

    @property
    def base_url(self) -> str:
        assert self._httpd is not None
        host, port = self._httpd.server_address[:2]
        return f"http://{host}:{port}" + ("/v1" if self.wire == "openai" else "")

    @property
    def chat_requests(self) -> list[Request]:
        return [r for r in self.requests if r.path.endswith(("/chat/completions", "/api/chat"))]

    def __enter__(self) -> FakeServer:
        server = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def log_message(self, *args):  # keep pytest output clean
                pass

            def do_POST(self):
                length = int(self.headers.get("content-length") or 0)
                raw = self.rfile.read(length)
                try:
                    body = json.loads(raw)
                except ValueError:
                    body = raw.decode("utf-8", errors="replace")
                request = Request("POST", self.path, {k.lower(): v for k, v in self.headers.items()}, body)
                with server._lock:
                    server.requests.append(request)
                expected = "/v1/chat/completions" if server.wire == "openai" else "/api/chat"
                if self.path != expected:
                    status = (openai_error(404, f"Unknown request URL: POST {self.path}", "invalid_request_error",
                                           "unknown_url") if server.wire == "openai"
                              else ollama_error(404, "404 page not found"))
                    return self._send(status.code, status.body, status.headers)
                rejection = server.reject(body) if server.reject and isinstance(body, dict) else None
                if rejection is not None:
                    return self._send(rejection.code, rejection.body, rejection.headers)
                with server._lock:
                    reply = server.replies[min(server._served, len(server.replies) - 1)]
                    server._served += 1
                if isinstance(reply, Hang):
                    server._stop.wait(reply.seconds)
                    self.close_connection = True
                    return
                if isinstance(reply, Status):
                    return self._send(reply.code, reply.body, reply.headers)
                return self._send(200, server._wire_answer(reply, body))

            def _send(self, code: int, body: Any, headers: dict[str, str] | None = None):
                data = (body if isinstance(body, str) else json.dumps(body)).encode()
                try:
                    self.send_response(code)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(len(data)))
                    for k, v in (headers or {}).items():
                        self.send_header(k, v)
                    self.end_headers()
                    self.wfile.write(data)
                except (BrokenPipeError, ConnectionResetError):
                    pass  # the client gave up (its timeout): nothing to tell it

        class Server(ThreadingHTTPServer):
            daemon_threads = True
            block_on_close = False

        self._httpd = Server(("127.0.0.1", 0), Handler)
        threading.Thread(target=self._httpd.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True).start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        assert self._httpd is not None
        self._httpd.shutdown()
        self._httpd.server_close()

    def _wire_answer(self, reply: Answer, body: dict) -> dict:
        model = body.get("model", "m")
        prompt_tokens = sum(len(str(m.get("content", "")).split()) for m in body.get("messages", []))
        completion_tokens = len(str(reply.content or reply.tool_arguments or "").split())
        if self.wire == "ollama":
            return {
                "model": model,
                "created_at": "2025-01-01T00:00:00.000000Z",
                "message": {"role": "assistant", "content": reply.content or ""},
                "done": True,
                "done_reason": reply.finish_reason,
                "total_duration": 1_000_000,
                "load_duration": 100_000,
                "prompt_eval_count": prompt_tokens,
                "prompt_eval_duration": 500_000,
                "eval_count": completion_tokens,
                "eval_duration": 400_000,
            }
        message: dict[str, Any] = {"role": "assistant", "content": reply.content, "refusal": reply.refusal}
        if reply.tool_arguments is not None:
            message["content"] = None
            message["tool_calls"] = [{"id": "call_1", "type": "function",
                                      "function": {"name": "MissionSpec", "arguments": reply.tool_arguments}}]
        return {
            "id": f"chatcmpl-{self._served}",
            "object": "chat.completion",
            "created": 1735689600,
            "model": model,
            "system_fingerprint": "fp_fake",
            "choices": [{
                "index": 0,
                "message": message,
                "logprobs": None,
                "finish_reason": "tool_calls" if reply.tool_arguments is not None else reply.finish_reason,
            }],
            "usage": {"prompt_tokens": prompt_tokens, "completion_tokens": completion_tokens,
                      "total_tokens": prompt_tokens + completion_tokens},
        }


# --- shared by the adapter tests ----------------------------------------------------------------

GOOD_L = json.dumps({"goal": {"type": "glyph", "text": "L"}})


def fast_settings(server_or_url, **overrides):
    """LLMSettings for a loopback server, with timeouts and backoff small enough for tests."""
    from planner_service.interpret.llm import LLMSettings

    url = server_or_url if isinstance(server_or_url, str) else server_or_url.base_url
    values = {"base_url": url, "model": "m", "timeout_s": 5.0, "connect_timeout_s": 2.0, "max_retries": 2,
              "backoff_s": 0.01, "max_backoff_s": 0.05, **overrides}
    return LLMSettings(**values)


# --- the committed hand-made cassettes (tests/cassettes/) -----------------------------------------

_FIXTURES = {
    # wire: (replies, what they are, the port the fixture claims)
    "openai": ([Status(429, RATE_LIMITED["openai"].body, {"retry-after": "0"}),
                Answer("Sure! An L it is: a stem and a foot."), Answer(f"```json\n{GOOD_L}\n```")],
               "a 429, then prose without JSON, then the spec in a code fence", 8000),
    "ollama": ([Answer('{"goal": {"type": "glyph", "text": "L"'), Answer(GOOD_L)],
               "truncated JSON, then the spec", 11434),
}
_WIRE_NAMES = {"openai": "OpenAI's chat-completions", "ollama": "Ollama's /api/chat"}


def write_fixture_cassettes(directory: Path) -> list[Path]:
    """Record `tessera plan` against the fakes and mark the cassettes as hand-made fixtures.

        .venv/bin/python tests/llm_servers.py     # after a change to the prompts or the repair wording
    """
    import tempfile

    from planner_service.cli import main

    written = []
    for wire, (replies, story, port) in _FIXTURES.items():
        with tempfile.TemporaryDirectory() as tmp, FakeServer(wire, replies) as server:
            code = main(["plan", "Build the letter L within the grid", "--adapter", wire, "--llm-base-url",
                         server.base_url, "--llm-model", "fake-model", "--record", tmp, "--time-limit", "5", "--json"])
            assert code == 0, f"the {wire} fixture run failed"
            host = server.base_url.split("/")[2]
            (recorded,) = Path(tmp).glob("*.json")
            data = json.loads(recorded.read_text().replace(host, f"127.0.0.1:{port}"))
        data.update(origin="hand-made", recorded_at="2025-01-01T00:00:00+00:00", note=(
            f"hand-made fixture in {_WIRE_NAMES[wire]} wire format (not from a real model): recorded with --record "
            f"from the loopback fake in tests/llm_servers.py, which answered {story}; the port was then set to {port}"))
        for interaction in data["interactions"]:
            interaction["duration_s"] = 0.0
        path = directory / f"{wire}-L-repair.json"
        path.write_text(json.dumps(data, indent=2, ensure_ascii=False) + "\n")
        written.append(path)
    return written


if __name__ == "__main__":
    import contextlib
    import io

    os.environ.update(TESSERA_LLM_BACKOFF_S="0", TESSERA_LLM_MAX_RETRIES="2")
    with contextlib.redirect_stdout(io.StringIO()):
        paths = write_fixture_cassettes(Path(__file__).with_name("cassettes"))
    print("wrote", *paths)

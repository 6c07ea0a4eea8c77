"""The explorer's web server: Starlette routes over :mod:`hexdesign.explore.compute`.

Routes (JSON bodies, ``Content-Type: application/json``; answers JSON unless said):

* ``GET /``: the page; ``GET /static/...``: its script and style (package data);
* ``GET /api/state``: the starting problem, the examples, the limits;
* ``GET /api/example/{name}``: a packaged example's problem mapping;
* ``POST /api/region``: the regions (plain and inner bound);
* ``POST /api/details``: the deepest design, the boundary's attribution;
* ``POST /api/check``: one design's verdict and its 3-D poses;
* ``POST /api/export/yaml`` (text), ``/api/export/geojson``, ``/api/export/report``
  (HTML): also written into the output folder, and nowhere else.

Bad input answers 422 with ``{"error": {"message", "location", "text"}}``; a body
over :data:`~hexdesign.explore.compute.MAX_BODY_BYTES` 413; anything unexpected 500
with the exception's message: the server itself keeps running.

Cancellation: ``/api/region``, ``/api/details`` and ``/api/check`` bodies carry ``client`` (a page's
random id) and ``generation`` (its edit counter). The computations of a channel run
one at a time; a request overtaken by a newer generation of the same client is
answered 409 ``{"stale": true}`` without computing, or its result dropped if the
newer one arrived while it ran. The page also aborts its previous fetch.
"""

from __future__ import annotations

import asyncio
import json
import socket
import sys
import threading
from collections.abc import Awaitable, Callable
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hexdesign.explore import compute

if TYPE_CHECKING:  # pragma: no cover
    from starlette.applications import Starlette
    from starlette.requests import Request
    from starlette.responses import JSONResponse, Response

# Starlette (the extra hexdesign[explore]) is imported by the functions that use it,
# so that this module imports without it (the doctests collect every module).

__all__ = [
    "Running",
    "create_app",
    "free_socket",
    "is_loopback",
    "serve",
    "start_in_thread",
    "url_of",
]

_STATIC = Path(__file__).parent / "static"
_LOOPBACK = ("127.0.0.1", "localhost", "::1")


def _json(data: Any, status: int = 200) -> JSONResponse:
    from starlette.responses import JSONResponse

    return JSONResponse(data, status_code=status, headers={"Cache-Control": "no-store"})


def _error(exc: compute.InputError) -> JSONResponse:
    return _json({"error": exc.to_dict()}, exc.status)


def _refuse_constant(name: str) -> float:
    raise ValueError(f"expected finite numbers, got {name}")


async def _body(request: Request) -> Any:
    """The decoded JSON body, at most MAX_BODY_BYTES, finite numbers only."""
    kind = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if kind != "application/json":
        raise compute.InputError(
            f"expected Content-Type application/json, got {kind or 'none'!r}", status=415
        )
    declared = request.headers.get("content-length")
    limit = compute.MAX_BODY_BYTES
    if declared is not None and declared.isdigit() and int(declared) > limit:
        raise compute.InputError(
            f"request of {int(declared)} bytes exceeds the limit of {limit} bytes", status=413
        )
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > limit:
            raise compute.InputError(f"request exceeds the limit of {limit} bytes", status=413)
        chunks.append(chunk)
    try:
        return json.loads(b"".join(chunks), parse_constant=_refuse_constant)
    except (ValueError, RecursionError) as exc:
        raise compute.InputError(f"expected a JSON body: {exc}", status=400) from None


class _State:
    """The server's state: the starting problem, the output folder, the generations."""

    def __init__(self, initial: dict[str, Any], out_dir: Path, max_sets: int) -> None:
        self.initial = initial
        self.out_dir = out_dir
        self.max_sets = max_sets
        self.generations = compute.Generations()
        self._locks: dict[str, asyncio.Lock] = {}

    def lock(self, channel: str) -> asyncio.Lock:
        if channel not in self._locks:
            self._locks[channel] = asyncio.Lock()
        return self._locks[channel]


def _who(body: Any) -> tuple[str, int] | None:
    if not isinstance(body, dict):
        return None
    client, generation = body.get("client"), body.get("generation")
    if not isinstance(client, str) or len(client) > 100:
        return None
    if isinstance(generation, bool) or not isinstance(generation, int):
        return None
    return client, generation


async def _guarded(
    request: Request, func: Callable[[Any], Awaitable[Response]], *, channel: str | None = None
) -> Response:
    """Run ``func(body)``: errors become JSON answers, stale work is skipped or dropped."""
    state: _State = request.app.state.explorer
    try:
        body = await _body(request)
        who = _who(body) if channel else None
        if channel is None or who is None:
            return await func(body)
        client, generation = who
        state.generations.note(client, channel, generation)
        async with state.lock(channel):
            if state.generations.is_stale(client, channel, generation):
                return _json({"stale": True, "generation": generation}, 409)
            response = await func(body)
        if state.generations.is_stale(client, channel, generation):
            return _json({"stale": True, "generation": generation}, 409)
        return response
    except compute.InputError as exc:
        return _error(exc)
    except Exception as exc:  # the server keeps serving; the page shows the message
        message = f"internal error: {type(exc).__name__}: {exc} (please report it)"
        print(f"hexdesign explore: {message}", file=sys.stderr)
        return _json({"error": {"message": message, "location": "", "text": message}}, 500)


def _with_generation(result: dict[str, Any], body: Any) -> dict[str, Any]:
    who = _who(body)
    if who is not None:
        result["generation"] = who[1]
    return result


async def _index(request: Request) -> Response:
    from starlette.responses import FileResponse

    return FileResponse(_STATIC / "index.html", headers={"Cache-Control": "no-store"})


async def _state(request: Request) -> Response:
    return _json(request.app.state.explorer.initial)


async def _example(request: Request) -> Response:
    from hexdesign.model.errors import ProblemError
    from hexdesign.model.loading import example_problem, problem_to_dict

    try:
        problem = example_problem(request.path_params["name"])
    except ProblemError as exc:
        return _json({"error": {"message": exc.message, "location": "", "text": str(exc)}}, 404)
    return _json({"problem": problem_to_dict(problem), "source": problem.source})


async def _region(request: Request) -> Response:
    state: _State = request.app.state.explorer

    async def run(body: Any) -> Response:
        from starlette.concurrency import run_in_threadpool

        result = await run_in_threadpool(partial(compute.region, body, max_sets=state.max_sets))
        return _json(_with_generation(result, body))

    return await _guarded(request, run, channel="region")


async def _details(request: Request) -> Response:
    state: _State = request.app.state.explorer

    async def run(body: Any) -> Response:
        from starlette.concurrency import run_in_threadpool

        result = await run_in_threadpool(partial(compute.details, body, max_sets=state.max_sets))
        return _json(_with_generation(result, body))

    return await _guarded(request, run, channel="details")


async def _check(request: Request) -> Response:
    async def run(body: Any) -> Response:
        from starlette.concurrency import run_in_threadpool

        result = await run_in_threadpool(compute.check, body)
        return _json(_with_generation(result, body))

    return await _guarded(request, run, channel="check")


def _written(path: Path, out_dir: Path) -> str:
    return str(path.relative_to(out_dir.resolve()))


async def _export(
    request: Request, export: Callable[..., tuple[str, Path]], media_type: str, *, sized: bool
) -> Response:
    """Write one export into the output folder and send it back, with where it went."""
    state: _State = request.app.state.explorer

    async def run(body: Any) -> Response:
        from starlette.concurrency import run_in_threadpool
        from starlette.responses import Response

        options = {"max_sets": state.max_sets} if sized else {}
        async with state.lock("export"):
            text, path = await run_in_threadpool(partial(export, body, state.out_dir, **options))
        return Response(
            text,
            media_type=media_type,
            headers={"X-Written-To": _written(path, state.out_dir), "Cache-Control": "no-store"},
        )

    return await _guarded(request, run)


async def _export_yaml(request: Request) -> Response:
    return await _export(request, compute.export_yaml, "application/yaml", sized=False)


async def _export_geojson(request: Request) -> Response:
    return await _export(request, compute.export_geojson, "application/geo+json", sized=True)


async def _export_report(request: Request) -> Response:
    return await _export(request, compute.export_report, "text/html", sized=True)


def create_app(
    problem: Any,
    out_dir: str | Path,
    *,
    max_sets: int = compute.DEFAULT_MAX_SETS,
    allowed_hosts: list[str] | None = None,
) -> Starlette:
    """The explorer's ASGI application.

    Parameters
    ----------
    problem
        The :class:`hexdesign.Problem` the page starts from.
    out_dir
        The only folder the exports are written to (created when first needed).
    max_sets
        The problem size limit of each computation (see :func:`hexdesign.allowable_region`).
    allowed_hosts
        Host names the server answers to (others get 400): guards a loopback server
        against DNS rebinding. None: any.
    """
    from starlette.applications import Starlette
    from starlette.middleware import Middleware
    from starlette.middleware.trustedhost import TrustedHostMiddleware
    from starlette.routing import Mount, Route
    from starlette.staticfiles import StaticFiles

    if not (isinstance(max_sets, int) and max_sets >= 1):
        raise ValueError(f"max_sets: expected a positive integer, got {max_sets!r}")
    routes = [
        Route("/", _index),
        Route("/api/state", _state),
        Route("/api/example/{name}", _example),
        Route("/api/region", _region, methods=["POST"]),
        Route("/api/details", _details, methods=["POST"]),
        Route("/api/check", _check, methods=["POST"]),
        Route("/api/export/yaml", _export_yaml, methods=["POST"]),
        Route("/api/export/geojson", _export_geojson, methods=["POST"]),
        Route("/api/export/report", _export_report, methods=["POST"]),
        Mount("/static", StaticFiles(directory=_STATIC), name="static"),
    ]
    middleware = []
    if allowed_hosts is not None:
        middleware.append(Middleware(TrustedHostMiddleware, allowed_hosts=allowed_hosts))
    app = Starlette(routes=routes, middleware=middleware)
    app.state.explorer = _State(
        compute.initial_state(problem, max_sets=max_sets), Path(out_dir), max_sets
    )
    return app


def free_socket(host: str, port: int = 0) -> socket.socket:
    """A listening TCP socket on ``host``; port 0 takes a free one (no race with others)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError:
        sock.close()
        raise
    sock.listen(128)
    sock.set_inheritable(True)
    return sock


def url_of(sock: socket.socket) -> str:
    """The page's address for a socket from :func:`free_socket`."""
    host, port = sock.getsockname()[:2]
    shown = f"[{host}]" if ":" in host else host
    return f"http://{shown}:{port}/"


def serve(
    app: Starlette,
    sock: socket.socket,
    *,
    open_browser: bool = True,
    ready: Callable[[str], None] | None = None,
) -> None:
    """Serve ``app`` on ``sock`` until interrupted; ``ready(url)`` once it listens."""
    import uvicorn

    url = url_of(sock)
    config = uvicorn.Config(app, log_level="warning", lifespan="off", timeout_graceful_shutdown=2)
    server = uvicorn.Server(config)

    def announce() -> None:
        while not server.started and not server.should_exit:
            threading.Event().wait(0.02)
        if server.started:
            if ready is not None:
                ready(url)
            if open_browser:
                import webbrowser

                webbrowser.open(url)

    threading.Thread(target=announce, daemon=True).start()
    server.run(sockets=[sock])


def is_loopback(host: str) -> bool:
    """Whether ``host`` names this machine only."""
    return host in _LOOPBACK or host.startswith("127.")


class Running:
    """An explorer served from a background thread (:func:`start_in_thread`)."""

    def __init__(self, server: Any, thread: threading.Thread, url: str) -> None:
        self._server = server
        self._thread = thread
        self.url = url

    def stop(self, timeout: float = 10.0) -> None:
        """Stop serving and wait for the thread."""
        self._server.should_exit = True
        self._thread.join(timeout)

    def __enter__(self) -> Running:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def start_in_thread(app: Starlette, host: str = "127.0.0.1", port: int = 0) -> Running:
    """Serve ``app`` from a daemon thread (for notebooks, tests and benchmarks).

    Returns once the server listens; ``Running.url`` is its address, ``stop()`` ends it.
    """
    import uvicorn

    sock = free_socket(host, port)
    config = uvicorn.Config(app, log_level="warning", lifespan="off", timeout_graceful_shutdown=2)
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    while not server.started:
        if not thread.is_alive():
            raise RuntimeError("the explorer's server thread stopped before listening")
        threading.Event().wait(0.01)
    return Running(server, thread, url_of(sock))

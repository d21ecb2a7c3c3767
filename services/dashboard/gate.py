"""The live view's HTTP side: what every request passes (its host, the origin of a form, the
login when a password is set), the headers that keep the page to itself, the page's assets,
and the login and logout with their sessions and the throttle on wrong passwords."""

from __future__ import annotations

import asyncio
import re
import time
from collections.abc import Awaitable, Callable
from importlib import resources
from typing import Final

from aiohttp import web

from services.dashboard.auth import Sessions, Throttle, password_matches
from services.dashboard.hosts import Hosts

#: An HTTP request body (the login form) may be this long.
MAX_BODY: Final = 16 * 1024
COOKIE: Final = "whynav_live"
#: Wrong-password answers held back at once, at most; beyond, a login is answered 429 at
#: once (a flood of guesses, more than a person types).
HELD_LOGINS: Final = 32
#: Paths anyone may fetch when a password is set.
PUBLIC: Final = frozenset({"/login", "/style.css", "/favicon.svg"})
ASSETS: Final = {
    "/": ("index.html", "text/html"),
    "/app.js": ("app.js", "text/javascript"),
    "/style.css": ("style.css", "text/css"),
    "/favicon.svg": ("favicon.svg", "image/svg+xml"),
}
_HOST_CHARS = re.compile(r"^[A-Za-z0-9.\-:\[\]]{1,260}$")


def load_assets() -> dict[str, tuple[bytes, str]]:
    """The page's files, read once from the package (so the page works with no internet)."""
    folder = resources.files("services.dashboard").joinpath("static")
    files = {
        path: (folder.joinpath(name).read_bytes(), kind) for path, (name, kind) in ASSETS.items()
    }
    files["/login"] = (folder.joinpath("login.html").read_bytes(), "text/html")
    return files


class Gate:
    """`guard`, the middleware every request passes, and the routes of the assets, the login
    and the logout (`add_routes`). With `password` None there is no login."""

    def __init__(self, password: str | None, hosts: Hosts) -> None:
        self.password = password
        self.hosts = hosts
        self.assets = load_assets()
        self.sessions = Sessions()
        self.throttle = Throttle()
        #: Wrong passwords whose answers are being held back.
        self._held = 0

    def add_routes(self, router: web.UrlDispatcher) -> None:
        for path in self.assets:
            if path != "/login":
                router.add_get(path, self._asset)
        router.add_get("/login", self._login_page)
        router.add_post("/login", self._login)
        router.add_post("/logout", self._logout)

    @web.middleware
    async def guard(
        self, request: web.Request, handler: Callable[[web.Request], Awaitable[web.StreamResponse]]
    ) -> web.StreamResponse:
        """Refuses names it was not started for (DNS rebinding) and forms from other sites,
        asks for the login when a password is set, and gives every response the headers that
        keep the page to itself."""
        try:
            if not self.hosts.allows(request.host):
                raise web.HTTPMisdirectedRequest(
                    text="this live view answers to its own address only"
                )
            if request.method == "POST" and not self._same_origin(request):
                raise web.HTTPForbidden(text="a page of another site may not post here")
            if (
                self.password is not None
                and request.match_info.http_exception is None
                and request.path not in PUBLIC
                and not self._logged_in(request)
            ):
                if request.path == "/":
                    raise web.HTTPSeeOther("/login")
                raise web.HTTPUnauthorized(text="log in first (/login)")
            response = await handler(request)
        except web.HTTPException as e:
            self._headers(e, request)
            raise
        if not response.prepared:
            self._headers(response, request)
        return response

    def _same_origin(self, request: web.Request) -> bool:
        return self.hosts.same_origin(request.headers.get("Origin"), request.host)

    def _headers(self, response: web.StreamResponse, request: web.Request) -> None:
        host = request.host if _HOST_CHARS.match(request.host or "") else ""
        sockets = f" ws://{host}" if host else ""
        response.headers["Content-Security-Policy"] = (
            "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
            f"connect-src 'self'{sockets}; form-action 'self'; frame-ancestors 'none'; "
            "base-uri 'none'"
        )
        response.headers["X-Content-Type-Options"] = "nosniff"
        # same-origin, not no-referrer: with no-referrer a browser sends its own page's form
        # with `Origin: null`, and the origin check could not tell it from a sandboxed page
        response.headers["Referrer-Policy"] = "same-origin"
        response.headers["Cache-Control"] = "no-store"

    def _logged_in(self, request: web.Request) -> bool:
        return self.sessions.valid(request.cookies.get(COOKIE), time.monotonic())

    async def _asset(self, request: web.Request) -> web.Response:
        body, kind = self.assets[request.path]
        return web.Response(body=body, content_type=kind, charset="utf-8")

    def _login_html(self, message: str = "") -> bytes:
        body, _ = self.assets["/login"]
        if message:
            body = body.replace(b"<!--message-->", message.encode())
        return body

    async def _login_page(self, request: web.Request) -> web.Response:
        if self.password is None or self._logged_in(request):
            raise web.HTTPSeeOther("/")
        return web.Response(body=self._login_html(), content_type="text/html", charset="utf-8")

    async def _login(self, request: web.Request) -> web.Response:
        if self.password is None:
            raise web.HTTPSeeOther("/")
        if self._held >= HELD_LOGINS:  # a flood: answered before its password is looked at
            response = web.Response(
                status=429,
                content_type="text/html",
                charset="utf-8",
                body=self._login_html("Too many wrong passwords at once: try again shortly."),
            )
            response.headers["Retry-After"] = str(round(self.throttle.cap))
            return response
        form = await request.post()
        given = form.get("password")
        now = time.monotonic()
        if not isinstance(given, str) or not password_matches(given, self.password):
            self._held += 1
            try:
                await asyncio.sleep(self.throttle.failed(now))  # slowing a guesser down
            finally:
                self._held -= 1
            return web.Response(
                status=401,
                content_type="text/html",
                charset="utf-8",
                body=self._login_html("That is not the password."),
            )
        response = web.HTTPSeeOther("/")
        response.set_cookie(
            COOKIE,
            self.sessions.open(now),
            httponly=True,
            samesite="Strict",
            path="/",
            max_age=int(self.sessions.lifetime),
        )
        raise response

    async def _logout(self, request: web.Request) -> web.Response:
        self.sessions.close(request.cookies.get(COOKIE))
        response = web.HTTPSeeOther("/login" if self.password is not None else "/")
        response.del_cookie(COOKIE, path="/")
        raise response

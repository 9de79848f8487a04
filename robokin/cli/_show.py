"""Serving a scene to the browser viewer, or writing it as HTML (``view`` and ``demo``)."""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from typing import TYPE_CHECKING, TextIO

from ._common import Parser, number, positive

if TYPE_CHECKING:
    from .._chain import Chain
    from ..ik import IKSolutions
    from ..typing import FloatArray


def viewer_arguments(p: Parser) -> None:
    """``--html``, ``--no-browser`` and ``--seconds``."""
    p.add_argument("--html", metavar="OUT.html", help="write a self-contained HTML file instead of serving")
    p.add_argument("--no-browser", action="store_true", help="do not open a web browser")
    p.add_argument("--seconds", type=number, metavar="S", help="serve for S seconds (default: until Ctrl-C)")
    p.add_argument(
        "--reach", metavar="MAP.npz", help="show a reachability map's voxels (written by robokin reach)"
    )
    p.add_argument(
        "--geometry",
        choices=("visual", "collision", "both"),
        default="visual",
        help="draw the visual geometry, the collision geometry, or both (default: visual)",
    )
    p.add_argument("--camera", nargs=3, type=number, metavar=("X", "Y", "Z"), help="camera position [m]")
    p.add_argument(
        "--target", nargs=3, type=number, metavar=("X", "Y", "Z"), help="point the camera looks at [m]"
    )
    p.add_argument(
        "--max-triangles",
        type=positive(int),
        metavar="N",
        help="simplify meshes above N triangles for display (the legend states the reduction)",
    )


def browser_available() -> bool:
    """Whether a graphical web browser can be opened from here."""
    import webbrowser

    unix = sys.platform.startswith(("linux", "freebsd", "openbsd", "netbsd"))
    if unix and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return False  # a terminal without a desktop (SSH, CI): only text browsers could start
    try:
        webbrowser.get()
    except webbrowser.Error:
        return False
    return True


def show(
    chain: Chain,
    q: FloatArray | None,
    target: FloatArray | None,
    solutions: IKSolutions | None,
    args: argparse.Namespace,
    out: TextIO,
    *,
    fallback_html: str | None,
) -> int:
    """Serve the scene to a browser, or write it as a self-contained HTML file.

    With ``--html`` the file is written and nothing is served. Otherwise the viewer serves on
    the loopback address; it opens the browser unless ``--no-browser``, or when no browser can
    be opened, in which case a ``fallback_html`` file is written instead (for the demo) or the
    URL is printed for the user to open (for ``view``).
    """
    import webbrowser

    from ..viz import Viewer

    browser = not args.no_browser and browser_available()
    html = args.html if args.html is not None else (None if browser else fallback_html)
    with Viewer(
        chain, q, serve=html is None, geometry=args.geometry, max_triangles=args.max_triangles
    ) as viewer:
        if args.camera is not None:
            viewer.set_camera(args.camera, args.target if args.target is not None else viewer.camera[1])
        elif args.target is not None:
            viewer.look_at(args.target)
        if target is not None:
            viewer.show_target(target)
        if solutions is not None and len(solutions):
            viewer.show_solutions(solutions)
        if args.reach is not None:
            from ..workspace import ReachabilityMap, show_map

            show_map(viewer, ReachabilityMap.load(args.reach))
        if html is not None:
            path = viewer.save_html(html).resolve()
            why = "" if args.html is not None else " (no web browser can be opened here)"
            out.write(f"wrote {path}{why}; open it in a web browser (it needs no server)\n")
            return 0
        out.write(f"viewer: {viewer.url}\n")
        if browser and not webbrowser.open(viewer.url, new=2):
            browser = False
        if not browser:
            out.write("open this address in a web browser on this machine (or run with --html FILE)\n")
        out.write("serving until Ctrl-C" if args.seconds is None else f"serving for {args.seconds:g} s")
        out.write(" (loopback only)\n")
        out.flush()
        wait(args.seconds)
    return 0


def wait(seconds: float | None) -> None:
    """Sleep for ``seconds`` (forever if None); Ctrl-C ends the wait quietly."""
    end = math.inf if seconds is None else time.monotonic() + seconds
    try:
        while (left := end - time.monotonic()) > 0:
            time.sleep(min(left, 1.0))
    except KeyboardInterrupt:
        pass

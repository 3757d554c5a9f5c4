"""Choosing the offscreen OpenGL platform, when a renderer is built (never at import).

EGL first (headless, works on Mesa's software rasteriser and on GPUs), OSMesa
as the fallback. MuJoCo reads ``MUJOCO_GL`` and PyOpenGL reads
``PYOPENGL_PLATFORM`` once, when they first load their GL modules, so the
choice is made once per process and both libraries are told the same one.
"""

from __future__ import annotations

import os
import sys

PLATFORMS = ("egl", "osmesa")
_INSTALL_HINT = {
    "egl": "apt-get install libegl1 libgl1-mesa-dri",
    "osmesa": "apt-get install libosmesa6",
}
_chosen: str | None = None


class RenderingUnavailable(RuntimeError):
    """No offscreen OpenGL platform works on this machine."""


def gl_platform() -> str:
    """Select (once) and return the offscreen GL platform: ``"egl"`` or ``"osmesa"``.

    Respects ``MUJOCO_GL``/``PYOPENGL_PLATFORM`` when the user set one of them;
    otherwise tries EGL, then OSMesa, by creating a 1x1 context with each.
    """
    global _chosen
    if _chosen is not None:
        return _chosen
    requested = (os.environ.get("MUJOCO_GL") or os.environ.get("PYOPENGL_PLATFORM") or "").lower()
    if requested and requested not in PLATFORMS:
        raise RenderingUnavailable(
            f"MUJOCO_GL/PYOPENGL_PLATFORM={requested!r} is not an offscreen platform; use one of {PLATFORMS}"
        )
    if "OpenGL" in sys.modules and not requested:
        # PyOpenGL already loaded with its default platform: it cannot switch now.
        requested = os.environ.get("PYOPENGL_PLATFORM", "egl")
    candidates = [requested] if requested else list(PLATFORMS)
    errors = []
    for name in candidates:
        try:
            _try(name)
        except Exception as e:  # noqa: BLE001 - report every platform's failure together
            errors.append(f"{name}: {type(e).__name__}: {e}".splitlines()[0])
            continue
        _chosen = name
        return name
    hints = " or ".join(_INSTALL_HINT[n] for n in candidates)
    raise RenderingUnavailable(
        f"no offscreen OpenGL platform works ({'; '.join(errors)}); install one: {hints}"
    )


def _try(name: str) -> None:
    os.environ["MUJOCO_GL"] = name
    os.environ["PYOPENGL_PLATFORM"] = name
    ctx = gl_context_class(name)(1, 1)
    ctx.make_current()
    ctx.free()


def gl_context_class(name: str | None = None):
    """MuJoCo's GLContext class for the chosen platform."""
    name = name or gl_platform()
    if name == "egl":
        from mujoco.egl import GLContext
    else:
        from mujoco.osmesa import GLContext
    return GLContext

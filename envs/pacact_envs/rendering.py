"""Offscreen MuJoCo renderers that are closed in time, also for envs nobody closed.

A ``mujoco.Renderer`` left to the garbage collector at interpreter exit is freed after MuJoCo's own exit hook
has terminated the EGL display, and prints ``Exception ignored in Renderer.__del__ ... EGLError``. Each
renderer made here is closed by its env's ``close()``, when the env is collected, or by an exit hook
registered after MuJoCo's (exit hooks run last-in first-out, so it runs before the display goes).
"""

from __future__ import annotations

import atexit
import weakref

import mujoco

_finalizers: set[weakref.finalize] = set()
_exit_hook_registered = False


def make_renderer(owner: object, model: mujoco.MjModel, size: int) -> tuple[mujoco.Renderer, weakref.finalize]:
    """A ``size`` x ``size`` renderer of ``model``, closed at the latest when ``owner`` is collected or at exit.

    :param owner: the env the renderer belongs to.
    :return: ``(renderer, close)``: calling ``close()`` closes the renderer once (later calls do nothing).
    """
    global _exit_hook_registered, _finalizers
    renderer = mujoco.Renderer(model, size, size)  # the first one also registers MuJoCo's EGL exit hook
    close = weakref.finalize(owner, renderer.close)
    close.atexit = False  # closed by _close_all, in time, instead of weakref's own (maybe earlier) exit hook
    _finalizers = {f for f in _finalizers if f.alive} | {close}
    if not _exit_hook_registered:
        atexit.register(_close_all)
        _exit_hook_registered = True
    return renderer, close


def _close_all() -> None:
    for close in list(_finalizers):
        close()

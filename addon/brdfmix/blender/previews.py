"""Thumbnails of the database materials as Blender icons (bpy.utils.previews), filled in the
background: a worker thread renders (or reads from the disk cache, core/thumbnails.py) and a timer
on Blender's main thread turns what is ready into previews, a few at a time, so the UI never waits.

    previews.request("builtin", cache_dir)    # starts the worker for that database (once)
    previews.icon_id("builtin", "gold-rough") # 0 until its thumbnail is ready
    previews.pump()                           # what the timer does (tests call it directly)

The collection is created by register() and freed by unregister() (the add-on's hooks)."""

import queue

import bpy

from ..core.jobs import BackgroundJob
from . import lifecycle

THUMBNAIL_SIZE = 96
_state = {"collection": None}
_jobs = {}  # source -> BackgroundJob rendering that database's thumbnails
_ready = queue.Queue()  # (source, name, pixels) from the workers
_ready_keys = set()  # (source, name) whose preview holds its thumbnail


def register():
    import bpy.utils.previews

    unregister()
    _state["collection"] = bpy.utils.previews.new()


def unregister():
    for job in _jobs.values():
        job.cancel()
    for job in _jobs.values():
        job.join(1.0)  # see props.Runtime.shutdown: a daemon thread still busy ends on its own
    _jobs.clear()
    _ready_keys.clear()
    while not _ready.empty():
        _ready.get_nowait()
    collection = _state["collection"]
    _state["collection"] = None
    if collection is not None:
        import bpy.utils.previews

        bpy.utils.previews.remove(collection)


def collection():
    return _state["collection"]


def _key(source, name):
    return f"{source}\n{name}"


def request(source, cache_dir=None, size=THUMBNAIL_SIZE):
    """Starts rendering the thumbnails of database `source` in a worker (no-op when running or
    done). The worker opens its own Database object, so it shares nothing with the main thread."""
    if _state["collection"] is None:
        return None
    job = _jobs.get(source)
    if job is not None and job.poll().state in ("running", "finished"):
        return job

    def work(progress):
        from ..core.database import open_database
        from ..core.thumbnails import ThumbnailCache, render_all

        database = open_database(source, cache_dir=cache_dir or None)
        cache = ThumbnailCache(cache_dir or None, size=size)
        render_all(
            database, cache, progress=progress, on_thumbnail=lambda name, pixels: _ready.put((source, name, pixels))
        )
        return len(database)

    from ..core.errors import Cancelled

    job = BackgroundJob(work, cancelled_types=(Cancelled,), name=f"brdfmix thumbnails {source}")
    _jobs[source] = job.start()
    lifecycle.add_timer(_tick, first_interval=0.05)
    return job


def job(source):
    return _jobs.get(source)


def preview(source, name):
    """The ImagePreview holding a material's thumbnail, None while it is not ready."""
    pcoll = _state["collection"]
    if pcoll is None or (source, name) not in _ready_keys:
        return None
    return pcoll.get(_key(source, name))


def icon_id(source, name):
    """The icon id of a material's thumbnail, 0 while it is not ready."""
    item = preview(source, name)
    return item.icon_id if item is not None else 0


def pump(budget=64):
    """Turns up to `budget` ready thumbnails into previews (main thread). -> how many."""
    pcoll = _state["collection"]
    done = 0
    from ..core.thumbnails import ICON_SIZE, icon, preview_pixels

    while done < budget:
        try:
            source, name, pixels = _ready.get_nowait()
        except queue.Empty:
            break
        if pcoll is None:
            continue
        key = _key(source, name)
        item = pcoll.get(key) or pcoll.new(key)
        item.image_size = (pixels.shape[1], pixels.shape[0])
        item.image_pixels_float.foreach_set(preview_pixels(pixels))
        small = icon(pixels, ICON_SIZE) if pixels.shape[0] % ICON_SIZE == 0 else pixels
        item.icon_size = (small.shape[1], small.shape[0])  # list rows draw the small icon
        item.icon_pixels_float.foreach_set(preview_pixels(small))
        _ready_keys.add((source, name))
        done += 1
    return done


def _tick():
    if pump():
        redraw()
    if any(j.poll().state == "running" for j in _jobs.values()) or not _ready.empty():
        return 0.2
    return None


def redraw():
    wm = getattr(bpy.context, "window_manager", None)
    for window in getattr(wm, "windows", ()):
        for area in window.screen.areas:
            if area.type in ("VIEW_3D", "PROPERTIES"):
                area.tag_redraw()

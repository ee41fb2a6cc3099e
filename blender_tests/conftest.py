"""Blender test fixtures: a fresh scene before each test, and what this Blender is."""

import os
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
if "BRDFMIX_SITE" in os.environ and os.environ["BRDFMIX_SITE"] not in sys.path:
    sys.path.insert(0, os.environ["BRDFMIX_SITE"])

import bpy  # noqa: E402


def pytest_report_header(config):
    return f"Blender {bpy.app.version_string} (Python {sys.version.split()[0]})"


@pytest.fixture(autouse=True)
def fresh_scene():
    from brdfmix.blender import render_scene

    render_scene.reset_scene()
    yield

"""The bundled Foxglove layout, ``sharewalk_layout.json`` (package data).

A 3D panel on ``/sharewalk/map`` and ``/sharewalk/scene`` following ``base_link``
(walker 0), three plot panels on ``/sharewalk/signals`` (walker 0's path errors, speeds,
authority and devices) and a log panel on ``/sharewalk/events``. It is in the format the
Foxglove app exports (``configById``, ``layout``); import it with the app's *Layouts*
menu, *Import from file...*, choosing the file :func:`layout_path` names
(``python -c "import sharewalk.live; print(sharewalk.live.layout_path())"``).
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Any

LAYOUT_FILE = "sharewalk_layout.json"


def layout_path() -> Path:
    """The installed layout file."""
    return Path(str(resources.files(__package__).joinpath(LAYOUT_FILE)))


def load_layout() -> dict[str, Any]:
    """The layout as a dict."""
    return json.loads(layout_path().read_text(encoding="utf-8"))


def layout_topics(layout: dict[str, Any]) -> set[str]:
    """Every topic the layout's panels name: the 3D panels' ``topics``, the plot series'
    message paths (the topic before the first ``.``) and the log panels' topic."""
    topics: set[str] = set()
    for config in layout["configById"].values():
        topics.update(config.get("topics", {}))
        for series in config.get("paths", []):
            topics.add(series["value"].split(".", 1)[0])
        if "topicToRender" in config:
            topics.add(config["topicToRender"])
    return topics

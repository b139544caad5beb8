"""``Map.show``: the map's page inline in Jupyter, else in the web browser."""

from __future__ import annotations

import html as _html
import tempfile
import webbrowser
from pathlib import Path


def _in_notebook() -> bool:
    try:
        from IPython import get_ipython  # type: ignore[import-not-found]
    except ImportError:
        return False
    shell = get_ipython()
    return shell is not None and "IPKernelApp" in getattr(shell, "config", {})


def show(page: str) -> str | None:
    """Displays ``page`` (the HTML of ``Map.to_html``) in a notebook's output, or writes it
    to a temporary ``.html`` file, opens that in the web browser and returns its path."""
    if _in_notebook():
        from IPython.display import HTML, display  # type: ignore[import-not-found]

        frame = (
            '<iframe style="width:100%;height:640px;border:0" srcdoc="'
            + _html.escape(page, quote=True)
            + '"></iframe>'
        )
        display(HTML(frame))
        return None
    with tempfile.NamedTemporaryFile("w", suffix=".html", prefix="graspmap-", delete=False, encoding="utf-8") as f:
        f.write(page)
    webbrowser.open(Path(f.name).as_uri())
    return f.name

"""The web ground station (``dolphin-gcs web``): a page that draws the vehicle swimming.

``state`` builds the page's messages from a client (the same for live and replay),
``live`` is the vehicle thread that owns the link, ``replay`` reads a .tlog into states,
``server`` is the aiohttp application (page, ``/api/state``, ``/ws``), ``static/`` is the
page: plain HTML, one script, canvases. The messages are documented in docs/web.md.
"""

"""The desktop window, in pyglet (the only package of racer that imports it).

- ``app.py``: the shell: one window, the fixed-step loop, the pages and what they share;
  ``keys.py``: the race page's key map (dispatch, F1 help and the docs' table);
  ``pace.py``: how many ticks a frame runs; ``options.py``: what the window is started
  with; ``launch.py``: the entry for ``racer play`` and ``racer race`` (it sets pyglet's
  options first); ``display.py``: whether a screen is there, the GL config;
  ``frames.py``: the gymnasium environment's frames (``render_mode``).
- ``pages/``: what the window shows, one at a time, each with its own event handlers:
  the picker of brains (``picker.py``, its settings ``settings.py``), a running session
  or race (``race.py``), the track editor (``editor.py``).
- ``world/``: the world drawn in world px: the track, cars, debug view (``render.py``,
  ``scene.py``), the camera, triangles and shaders (``mesh.py``), text in the world.
- ``panels/``: what is drawn in window px over the world: the HUD, leaderboard, chart,
  minimap, network view (``race_panels.py`` places them), and the overlay (help, plots).
"""

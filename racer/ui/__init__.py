"""The desktop window, in pyglet (the only package of racer that imports it).

- ``app.py``: the shell: one window, the fixed-step loop, the pages and what they share
  (the options, the runs kept, the overlay, the keyboard); ``keys.py``: the race page's
  key map (its dispatch, the F1 help and the docs' key table); ``runs.py``: a run the
  window drives, and where it saves (a run directory of its own); ``pace.py``: how many
  ticks a frame runs; ``options.py``: what the window is started with; ``launch.py``: the
  entry for ``racer play`` and ``racer race`` (it sets pyglet's options first);
  ``display.py``: whether a screen is there, the GL config; ``frames.py``: the gymnasium
  environment's frames (its ``render_mode``).
- ``pages/``: what the window shows, one page at a time, each with its own event
  handlers: the picker of brains (``picker.py``, its settings ``settings.py``), a running
  session or race (``race.py``), the track editor (``editor.py``).
- ``world/``: the world drawn in world px: the track, the cars, the debug view
  (``render.py``, per race ``scene.py``), the camera, triangles and shaders (``mesh.py``),
  text that stands in the world (``worldtext.py``).
- ``panels/``: what is drawn in window px over the world: the HUD, the leaderboard, the
  chart, the minimap, the network view (``race_panels.py`` places them), and the overlay
  (the help, a plot, the countdown, the results).
"""
